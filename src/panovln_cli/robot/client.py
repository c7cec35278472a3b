"""The trial loop (§4.3): capture -> request -> execute the returned prefix -> repeat until the
policy stops, the trial times out or the call budget is spent. Synchronous by default, as in the
paper; ``asynchronous=True`` requests the next plan (for the pose the robot will reach) while the
robot still executes the tail of the current prefix.

History spacing (DESIGN §4.6): the runner captures the observation after each executed action and
sends, with each request, those since the previous request except the last (which is the
request's ``image``) as ``frames``, so the server's history holds one frame per executed action
as in training and simulation. With ``asynchronous=True`` the request leaves before the rest of
the prefix is executed: a simulated robot renders the frames of the actions still to run
(``capture_after_each``), a real robot sends its current frame for them (as it does for ``image``).

Every trial writes the DESIGN §4.4 log. Any server failure (unreachable, too slow, an error
answer) or robot fault stops the robot and ends the trial with reason ``abort``; the log stays
valid JSONL with a final ``end`` event.
"""

from __future__ import annotations

import logging
import time
import uuid
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..erp import resize
from ..errors import PanovlnError, RobotError, ServerError, ServerUnreachableError
from ..trial_log import TrialLog
from .base import Robot
from .plan_client import PlanClient, PlanReply
from .protocol import encode_jpeg

log = logging.getLogger(__name__)
Judge = Callable[["TrialResult"], "tuple[bool | None, float | None]"]
DEFAULT_ACTION_S = 0.5  # --async before any action was timed: 0.25 m at 0.5 m/s
DEFAULT_RTT_S = 1.0  # --async before any call was timed


@dataclass
class TrialResult:
    log_path: Path
    reason: str
    calls: int = 0
    steps: int = 0
    stop_called: bool = False
    success: bool | None = None
    ne: float | None = None
    detail: str | None = None
    elapsed_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)
    error: PanovlnError | None = None  # an abort's cause, with its type (ServerError, RobotError, ...)

    def abort_error(self, server_url: str | None = None) -> PanovlnError | None:
        """The error to report for an aborted trial (``None`` otherwise): a :class:`ServerError` (or
        subclass) when the server failed, else a :class:`RobotError`; what/where/fix for the user."""
        if self.reason != "abort":
            return None
        cls = type(self.error) if isinstance(self.error, ServerError) else RobotError
        fix = "the robot was stopped and the log is complete; fix the cause and run a new trial"
        if isinstance(self.error, ServerUnreachableError):
            fix = (f"start the policy server first (panovln serve-robot --server ...) or correct --server-url "
                   f"(now {server_url}); the robot was stopped and the log is complete")
        return cls(f"the trial was aborted: {self.detail}", where=str(self.log_path), fix=fix)


@dataclass
class TrialSettings:
    instruction: str
    setting: str | None = None
    max_calls: int = 200
    trial_timeout_s: float = 600.0
    jpeg_quality: int = 90
    send_width: int | None = 960
    asynchronous: bool = False
    async_min_tail: int = 1
    session: str | None = None


class _Abort(Exception):
    def __init__(self, detail: str, error: PanovlnError, fault: bool = False):
        super().__init__(detail)
        self.detail = detail
        self.error = error  # the typed cause
        self.fault = fault


class TrialRunner:
    def __init__(self, robot: Robot, client: PlanClient, settings: TrialSettings, log_path: str | Path, *,
                 start_fields: dict | None = None, clock: Callable[[], float] = time.monotonic):
        self.robot = robot
        self.client = client
        self.s = settings
        self.log = TrialLog(log_path, clock=clock)
        self.clock = clock
        self.session = settings.session or f"{robot.name}-{uuid.uuid4().hex[:10]}"
        self.start_fields = start_fields or {}
        self.calls = 0
        self.steps = 0
        self._moving = False
        self._rtt: list[float] = []
        self._durations: list[float] = []
        self._frames: list[bytes] = []  # JPEGs after each action executed since the last request's image
        self._warned: set[str] = set()

    # ------------------------------------------------------------------ events
    def _motion(self, on: bool) -> None:
        if on and not self._moving:
            self.log.write("motion_start")
        elif not on and self._moving:
            try:
                self.robot.halt()
            finally:
                self.log.write("motion_end")
        self._moving = on

    def _pose(self) -> None:
        pos, yaw = self.robot.pose()
        self.log.pose(pos, yaw)

    def _elapsed(self) -> float:
        return self.log.now()

    # ------------------------------------------------------------------ calls
    def _encode(self, image: Any) -> bytes:
        """An RGB frame as the JPEG the server gets (already-encoded bytes pass through)."""
        if isinstance(image, bytes):
            return image
        w = self.s.send_width
        if w is not None and image.shape[1] > w:  # 1920x960 camera -> 960x480: 4x less to send and decode
            image = resize(image, w, w // 2)
        return encode_jpeg(image, self.s.jpeg_quality)

    def _request(self, image: Any, step: int, frames: list[Any] | None = None) -> PlanReply:
        """One call for ``step``: ``image`` is the observation there, ``frames`` those after each action
        executed since the previous request's step except the last (E - 1), oldest first."""
        call = self.calls
        self.calls += 1
        jpeg = self._encode(image)
        sent = [self._encode(f) for f in frames or ()]
        self.log.write("request", call=call, step=step, frames=len(sent))
        try:
            reply = self.client.plan(jpeg, instruction=self.s.instruction, session=self.session,
                                     reset=(call == 0), step=step, frames=sent)
        except ServerError as exc:
            raise _Abort(f"call {call}: {exc.what}", exc) from exc
        self._rtt.append(reply.round_trip_s)
        extra = {"warnings": list(reply.warnings)} if reply.warnings else {}
        self.log.write("response", call=call, latency_s=round(reply.latency_s, 6), executed=reply.execute,
                       actions=reply.actions, uncertainty=[round(u, 6) for u in reply.uncertainty],
                       round_trip_s=round(reply.round_trip_s, 6), model=reply.model, **extra)
        for w in reply.warnings:
            if w not in self._warned:
                self._warned.add(w)
                log.warning("policy server (call %d): %s", call, w)
        return reply

    def _take_frames(self) -> list[bytes]:
        frames, self._frames = self._frames, []
        return frames

    def _execute(self, action: str) -> None:
        t0 = self.clock()
        try:
            self.robot.execute(action)
        except RobotError as exc:
            raise _Abort(f"robot fault during '{action}': {exc.what}", exc, fault=True) from exc
        self._durations.append(self.clock() - t0)
        self.steps += 1
        self._pose()

    def _remaining_s(self, actions: list[str]) -> float:
        """Expected time to execute ``actions``: the robot's own model if it has one, else measured."""
        est = getattr(self.robot, "action_duration", None)
        if est is not None:
            return float(sum(est(a) for a in actions))
        recent = self._durations[-20:]
        per_action = sum(recent) / len(recent) if recent else DEFAULT_ACTION_S
        return per_action * len(actions)

    def _rtt_estimate(self) -> float:
        if not self._rtt:
            return DEFAULT_RTT_S
        return sorted(self._rtt)[len(self._rtt) // 2]

    def _time_to_request(self, remaining: list[str]) -> bool:
        """--async: issue the next request once the rest of the prefix lasts about one round trip."""
        return len(remaining) <= self.s.async_min_tail or self._remaining_s(remaining) <= self._rtt_estimate()

    # ------------------------------------------------------------------ loop
    def run(self, judge: Judge | None = None) -> TrialResult:
        start = {"setting": self.s.setting, "instruction": self.s.instruction, "session": self.session,
                 "robot": self.robot.name, "mode": "async" if self.s.asynchronous else "sync",
                 "server_url": getattr(self.client, "url", None), **self.start_fields}
        self.log.write("start", **start)
        reason, detail, stop_called, fault = "abort", None, False, False
        error: PanovlnError | None = None
        interrupted = False
        pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="plan") if self.s.asynchronous else None
        try:
            self._pose()
            reason, stop_called = self._loop(pool)
        except _Abort as exc:
            reason, detail, fault, error = "abort", exc.detail, exc.fault, exc.error
        except KeyboardInterrupt:
            reason, detail, interrupted = "abort", "interrupted by the operator (Ctrl-C)", True
        except PanovlnError as exc:
            reason, detail, fault, error = "abort", exc.what, isinstance(exc, RobotError), exc
        except Exception as exc:  # never leave a moving robot behind
            reason, detail, fault = "abort", f"{type(exc).__name__}: {exc}", True
            error = RobotError(detail)
        finally:
            if reason == "abort":
                self.robot.emergency_stop(fault=fault)
                if self._moving:
                    self.log.write("motion_end")
                    self._moving = False
            else:
                self._motion(False)
            if pool is not None:
                pool.shutdown(wait=False, cancel_futures=True)
        result = TrialResult(self.log.path, reason, self.calls, self.steps, stop_called, detail=detail,
                             elapsed_s=self._elapsed(), error=error)
        if judge is not None and not interrupted:
            try:
                result.success, result.ne = judge(result)
            except Exception as exc:  # an operator typo must not lose the log
                log.warning("operator judgement failed: %s", exc)
        self.log.write("end", reason=reason, success=result.success, ne=result.ne, detail=detail,
                       calls=self.calls, steps=self.steps, stop_called=stop_called)
        self.log.close()
        if interrupted:
            raise KeyboardInterrupt
        return result

    def _loop(self, pool: ThreadPoolExecutor | None) -> tuple[str, bool]:
        pending: Future | None = None
        reply: PlanReply | None = None
        while True:
            if reply is None:
                if self.calls >= self.s.max_calls:
                    return "max_calls", False
                if self._elapsed() >= self.s.trial_timeout_s:
                    return "timeout", False
                self._motion(False)
                reply = self._request(self.robot.capture(), self.steps, self._take_frames())
            prefix = reply.actions[: reply.execute]
            reply = None
            for i, action in enumerate(prefix):
                if action == "stop":
                    return "stop", True
                if self._elapsed() >= self.s.trial_timeout_s:
                    return "timeout", False
                if (pool is not None and pending is None and "stop" not in prefix
                        and self.calls < self.s.max_calls and self._time_to_request(prefix[i:])):
                    ahead = self._lookahead_images(prefix[i:])  # after each remaining action; last: image
                    frames = self._take_frames() + ahead[:-1]
                    pending = pool.submit(self._request, ahead[-1], self.steps + len(prefix) - i, frames)
                if pending is not None and pending.done() and pending.exception() is not None:
                    pending.result()  # the next plan failed: stop now, not after the prefix
                self._motion(True)
                self._execute(action)
                # the observation after this action is a 'frames' entry of the next request, unless that
                # request was already sent (async) or this is the prefix's last action (its view is the
                # next request's image) or a stop follows (no next request)
                if pending is None and i + 1 < len(prefix) and prefix[i + 1] != "stop":
                    self._frames.append(self._encode(self.robot.capture()))
            if pending is not None:
                if not pending.done():
                    self._motion(False)  # the robot stands while it waits for the plan
                try:
                    reply = pending.result()
                finally:
                    pending = None

    def _lookahead_images(self, remaining: list[str]) -> list[Any]:
        """The observations after each action of ``remaining`` (the last one is the image of a plan that
        starts there): rendered by a simulated robot, the current frame for all of them on a real one
        (the tail is short: ~one round trip of motion)."""
        each = getattr(self.robot, "capture_after_each", None)
        if each is not None:
            return list(each(remaining))
        after = getattr(self.robot, "capture_after", None)
        if after is not None:
            return [after(remaining[: k + 1]) for k in range(len(remaining))]
        return [self._encode(self.robot.capture())] * len(remaining)  # encoded once


def send_width_for(cfg: Any) -> int | None:
    """``robot.send_width``, raised to the width the policy wants its current panorama at (an RGB
    geometry encoder's input, PanoVGGT 1036x518): the encoder then gets the camera's pixels, not an
    upsampled 960-wide frame. ``None`` (send as captured) stays ``None``."""
    from ..policy.geometry_inputs import current_render_size

    w = cfg.robot.send_width
    size = current_render_size(cfg.policy)
    return max(int(w), int(size[0])) if w is not None and size else w


def run_trial(robot: Robot, cfg: Any, instruction: str, out_dir: str | Path, *, setting: str | None = None,
              asynchronous: bool | None = None, judge: Judge | None = None, server_url: str | None = None,
              token: str | None = None, start_fields: dict | None = None, name: str = "TRIAL.jsonl",
              client: PlanClient | None = None) -> TrialResult:
    """One trial against the server at ``server_url`` (default ``robot.server_url``); writes
    ``out_dir/name``. The robot is stopped (and closed by the caller) whatever happens."""
    rc = cfg.robot
    settings = TrialSettings(instruction=instruction, setting=setting or rc.setting, max_calls=rc.max_calls,
                             trial_timeout_s=rc.trial_timeout_s, jpeg_quality=rc.jpeg_quality,
                             send_width=send_width_for(cfg),
                             asynchronous=rc.asynchronous if asynchronous is None else asynchronous,
                             async_min_tail=rc.async_min_tail)
    own = client is None
    client = client or PlanClient(server_url or rc.server_url, timeout_s=rc.request_timeout_s, token=token,
                                  delay_s=rc.sim_network_delay_s if getattr(robot, "simulated", False) else 0.0)
    try:
        runner = TrialRunner(robot, client, settings, Path(out_dir) / name, start_fields=start_fields)
        return runner.run(judge)
    finally:
        if own:
            client.close()

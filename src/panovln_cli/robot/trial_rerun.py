"""Live Rerun recording of a robot trial (``serve-robot --sim/--go2 … --rerun FILE.rrd``).

The trial loop (``client.TrialRunner``) is not changed: the robot and the plan client it drives
are wrapped. :class:`RecordingPlanClient` logs the JPEGs sent with each request (the image at the
request's step, any history frames at theirs) and the plan that came back; :class:`RecordingRobot` logs every executed action and each
pose the loop reads. Entities and timelines are those of :mod:`panovln_cli.replay.rerun_log`
(``step`` = actions executed so far, plus ``trial_time``), so a trial and a replayed eval episode
look alike in the viewer. Recording never stops the robot: a failing log call is reported once
and recording is switched off for the rest of the trial.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)


class TrialRecording:
    """The recorder of one trial plus the step counter the two wrappers share."""

    def __init__(self, recorder: Any):
        self.recorder = recorder
        self.steps = 0
        self._lock = threading.Lock()
        self._failed = False

    def safe(self, fn: str, *args: Any, **kw: Any) -> None:
        if self._failed:
            return
        try:
            getattr(self.recorder, fn)(*args, **kw)
        except Exception as exc:  # noqa: BLE001 - never let the viewer file take the robot down
            self._failed = True
            log.warning("Rerun recording stopped (%s: %s); the trial goes on", type(exc).__name__, exc)

    def wrap(self, robot: Any, client: Any) -> tuple[RecordingRobot, RecordingPlanClient]:
        return RecordingRobot(robot, self), RecordingPlanClient(client, self)

    def end(self, result: Any) -> Path:
        """Log the trial's end (reason, success, NE) and close the file."""
        ne = f"{result.ne:.2f} m" if getattr(result, "ne", None) is not None else "?"
        level = "ERROR" if result.reason == "abort" else "INFO"
        text = (f"trial ended: {result.reason}; {result.calls} calls, {result.steps} actions; "
                f"success={result.success} NE={ne}" + (f"; {result.detail}" if result.detail else ""))
        self.safe("log_event", self.steps, text, level)
        return self.recorder.close()


class RecordingRobot:
    """A robot that reports its actions and poses to a :class:`TrialRecording` (else delegates)."""

    def __init__(self, robot: Any, rec: TrialRecording):
        self._robot = robot
        self._rec = rec

    def __getattr__(self, name: str) -> Any:  # name, simulated, action_duration, capture_after, …
        return getattr(self._robot, name)

    def pose(self) -> tuple[list[float], float]:
        pos, yaw = self._robot.pose()
        self._rec.safe("log_pose", self._rec.steps, pos, yaw)
        return pos, yaw

    def execute(self, action: str) -> None:
        self._rec.safe("log_action", self._rec.steps, action)
        self._robot.execute(action)  # a fault propagates to the loop, which aborts the trial
        with self._rec._lock:
            self._rec.steps += 1


class RecordingPlanClient:
    """A plan client that reports each request's frame and each returned plan."""

    def __init__(self, client: Any, rec: TrialRecording):
        self._client = client
        self._rec = rec

    def __getattr__(self, name: str) -> Any:  # url, health, close, …
        return getattr(self._client, name)

    def plan(self, jpeg: bytes, **kw: Any) -> Any:
        """Forwards the call unchanged; logs ``jpeg`` at the request's ``step`` and, when the request
        carries history ``frames`` (the views after the actions executed since the previous request,
        the last one excepted: DESIGN §4.6), each of those at its own step before it."""
        step = int(kw.get("step", self._rec.steps))
        frames = list(kw.get("frames") or ())
        for j, f in enumerate(frames):
            if step - len(frames) + j >= 0:
                self._rec.safe("log_observation", step - len(frames) + j, jpeg=f)
        self._rec.safe("log_observation", step, jpeg=jpeg)
        reply = self._client.plan(jpeg, **kw)
        self._rec.safe("log_plan", step, reply.actions, reply.uncertainty, reply.execute,
                       latency_s=reply.latency_s)
        return reply


def open_trial_recording(path: str | Path, *, instruction: str, tdmap: Any = None,
                         reference: Sequence[Any] | None = None, goal: Any = None,
                         success_radius: float | None = None, up: str = "y", name: str | None = None
                         ) -> TrialRecording:
    """Start the file: on a simulator's top-down map when ``tdmap`` is given, else in the odometry
    ground plane (``up``: the vertical axis, "y" for simulated robots, "z" for the Go2)."""
    from ..replay.rerun_log import GroundPlane, MapPlane, RerunRecorder

    plane = MapPlane(tdmap) if tdmap is not None else GroundPlane(up)
    recorder = RerunRecorder(path, plane=plane, live=True, name=name)
    recorder.log_scene(tdmap=tdmap, reference=reference if reference is not None and len(reference) else None,
                       goal=goal, success_radius=success_radius, instruction=instruction)
    recorder.log_event(0, "trial started")
    return TrialRecording(recorder)

"""The framework-free core of the policy server: sessions, history, batched model calls and the
execution strategy. ``server.py`` puts HTTP around it; tests drive it directly too.

Batching (``robot.max_batch``, ``robot.batch_wait_ms``): requests of concurrent sessions are queued;
the thread of one waiting request (the leader) forms a batch of at most ``max_batch`` of them, one
per session, in arrival order, once the batch is full or ``batch_wait_ms`` after its first request
arrived, and runs it as one ``policy.plan_batch`` call (a loop of ``plan`` for policies without
it); requests that arrive while a call runs join the next batch. Each request keeps its own
session, history and episode id, and its answer is the one it gets alone. A request whose inputs
are bad (unknown session, step backwards) is answered alone and the rest run; when a batched call
raises, each sample is retried alone, so only the samples that fail by themselves fail.

History spacing (DESIGN §4.6): a session's history holds one frame per executed action, as in
training and simulation. A call carries ``frames``, the observations after each action executed
since its previous call except the last (that one is ``image``); their count is checked against
the change in ``step`` (:func:`~.protocol.expected_frames`) when the request's turn comes, against
the state the previous batch committed (a mismatch is a 422 and leaves the session as it was). A
call without ``frames`` whose step advanced by more than one (an older client) is accepted as
before, the history then gains only ``image``, and its answer carries a ``warnings`` entry.
"""

from __future__ import annotations

import itertools
import logging
import math
import threading
import time
from collections import OrderedDict, deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..cge import ExecutionStrategy, make_strategy, truncate_at_stop
from ..erp import resize
from ..policy.base import ListHistory, PolicyInput
from .protocol import PlanRequest, PlanResponse, ProtocolError, exact_erp, expected_frames

# u_i = -log q_i(a) is +inf when q_i(a) = 0; strict JSON has no infinity, so it travels capped
# (any cap far above the CGE budget gives the same E).
MAX_WIRE_UNCERTAINTY = 1e6
FRAMES_WARNING = ("history spaced one frame per call: step went from {since} to {step} but the call sent no "
                  "'frames', so the server's history gained only 'image' where {n} more observations belong, "
                  "and covers more ground per frame than the policy was trained on (one frame per executed "
                  "action). Send the observations after each executed action except the last as repeated "
                  "'frames' JPEG parts, oldest first ({n} here); the panovln client does.")
log = logging.getLogger(__name__)


def default_model_id(policy: Any) -> str:
    """``model`` of the responses: the policy's ``model_id``, else ``name:source`` (e.g. panovln:tiny:qwen3_5)."""
    mid = getattr(policy, "model_id", None)
    if mid:
        return str(mid)
    name = str(getattr(policy, "name", "policy"))
    source = getattr(policy, "source", None)
    return f"{name}:{source}" if source else name


@dataclass(frozen=True)
class SessionEpisode:
    """What ``policy.reset`` and ``PolicyInput.episode_id`` see for one trial of a session.

    ``episode_id`` is ``"<session>#<n>"``, unique per trial for the server's lifetime (``#`` is not
    allowed in session names), so per-episode state in the policy (the PanoVLN history-feature
    cache, the random policy's seed) is kept apart per session and never leaks from an earlier
    trial that reused the session name."""

    episode_id: str
    instruction_text: str


@dataclass(frozen=True)
class BatchRecord:
    """One policy call of the server as the batcher formed it (``PlanService.batch_log()``)."""

    sessions: tuple[str, ...]  # the sessions planned in this call, in arrival order
    closed: str  # "full" (max_batch requests were waiting) | "wait" (batch_wait_ms after the first arrival)
    waited_s: float  # first request's arrival -> the batch was formed (includes any running call before it)
    left_waiting: int  # requests still queued when the call started (later arrivals, same-session repeats)

    @property
    def size(self) -> int:
        return len(self.sessions)


@dataclass
class _Pending:
    """A request in the batcher's queue; ``done`` once ``response`` or ``error`` is set."""

    req: PlanRequest
    image: np.ndarray
    stored: np.ndarray
    arrived: float
    frames: list[np.ndarray] = field(default_factory=list)  # 'frames', stored at the history size
    warnings: list[str] = field(default_factory=list)
    done: bool = False
    response: PlanResponse | None = None
    error: BaseException | None = None


@dataclass
class Session:
    instruction: str
    episode: SessionEpisode | None = None
    history: ListHistory = field(default_factory=ListHistory)
    step: int = 0
    calls: int = 0
    last_used: float = field(default_factory=time.monotonic)


def decode_need(policy: Any, cfg: Any) -> tuple[int, int] | None:
    """The largest (W, H) the policy resizes a received panorama to — its current ERP, its history ERP and
    an RGB geometry encoder's input (``render_size``) — which a reduced JPEG decode must still cover;
    ``None`` (decode at full size) with ``robot.decode_reduced`` off or perspective observations (views
    sampled from the full panorama)."""
    from ..config.sections.policy import PolicyConfig

    pol = getattr(policy, "cfg", None)
    pol = pol if isinstance(pol, PolicyConfig) else cfg.policy  # a checkpoint's own sizes where it has them
    if not getattr(cfg.robot, "decode_reduced", False) or pol.observation != "erp":
        return None
    sizes = [tuple(pol.current_erp_size), tuple(pol.history_erp_size)]
    render = getattr(policy, "render_size", None)
    if render:
        sizes.append(tuple(render))
    return max(int(w) for w, _ in sizes), max(int(h) for _, h in sizes)


class PlanService:
    """Holds one loaded policy and the per-session frame histories; one (batched) model call at a time."""

    def __init__(self, policy: Any, cfg: Any, *, model_id: str | None = None,
                 strategy: ExecutionStrategy | None = None):
        self.policy = policy
        self.cfg = cfg
        self.model_id = model_id or default_model_id(policy)
        self.strategy = strategy or make_strategy(cfg.cge)
        self.keep = int(cfg.robot.session_history)
        self.max_sessions = int(cfg.robot.max_sessions)
        # history frames are stored at the size the policy encodes them (policy.history_erp_size),
        # never at the arrival size: memory per session is bounded by the config alone
        pol = cfg.policy
        size = pol.history_erp_size if pol.observation == "erp" else pol.current_erp_size  # perspective: sampled later
        self.history_size = tuple(int(v) for v in size)
        self.decode_need = decode_need(policy, cfg)
        self._sessions: OrderedDict[str, Session] = OrderedDict()
        self._trials = itertools.count(1)
        self._model_lock = threading.Lock()  # serialises policy calls (one GPU, one model)
        self._sessions_lock = threading.Lock()
        self.max_batch = int(getattr(cfg.robot, "max_batch", 1))
        self.batch_wait_s = float(getattr(cfg.robot, "batch_wait_ms", 0.0)) / 1000.0
        self._cond = threading.Condition()  # guards the queue and the leader flag
        self._queue: list[_Pending] = []
        self._leading = False
        self._batches: deque[BatchRecord] = deque(maxlen=1024)

    # ------------------------------------------------------------------ sessions
    def sessions(self) -> list[str]:
        with self._sessions_lock:
            return list(self._sessions)

    def reset(self, session: str) -> bool:
        with self._sessions_lock:
            return self._sessions.pop(session, None) is not None

    def memory_bound_bytes(self) -> int:
        """Upper bound of the stored history pixels: sessions x frames x one history frame."""
        w, h = self.history_size
        return self.max_sessions * self.keep * w * h * 3

    def stored_bytes(self) -> int:
        with self._sessions_lock:
            return sum(f.nbytes for sess in self._sessions.values() for f in sess.history.frames)

    def _install(self, name: str, sess: Session) -> None:
        with self._sessions_lock:
            self._sessions[name] = sess
            self._sessions.move_to_end(name)
            while len(self._sessions) > self.max_sessions:
                self._sessions.popitem(last=False)

    def _session_for(self, req: PlanRequest, n_frames: int = 0) -> tuple[Session, str | None]:
        """The session this call plans in (a reset builds a new one that is installed only on success)
        and the history-spacing warning for a call without ``frames``, if it needs one."""
        with self._sessions_lock:
            if req.reset:
                episode = SessionEpisode(f"{req.session}#{next(self._trials)}", req.instruction)
                sess = Session(req.instruction, episode=episode, step=req.step)
                return sess, self._check_frames(req, None, n_frames)
            sess = self._sessions.get(req.session)
            if sess is None:
                raise ProtocolError("unknown session", f"session {req.session!r} is not open on this server; "
                                    "start it with reset=true", 404)
            if req.instruction != sess.instruction:
                raise ProtocolError("instruction changed", f"session {req.session!r} was opened with another "
                                    "instruction; send reset=true to start a new trial", 409)
            if req.step < sess.step:
                raise ProtocolError("bad step", f"step {req.step} is before the session's last step "
                                    f"{sess.step}; steps count executed actions and never decrease", 409)
            warning = self._check_frames(req, sess.step, n_frames)
            self._sessions.move_to_end(req.session)
            return sess, warning

    @staticmethod
    def _check_frames(req: PlanRequest, previous: int | None, n_frames: int) -> str | None:
        """422 when ``frames`` were sent and their count disagrees with the change in ``step``; the
        warning text when none were sent but some were due (an older client)."""
        want = expected_frames(req.step, previous)
        since = "trial start" if previous is None else f"step {previous}"
        if n_frames and n_frames != want:
            rule = ("a reset call at step s carries s frames (the observations at steps 0..s-1)"
                    if previous is None else "a call after E executed actions carries E - 1 frames")
            raise ProtocolError("frames mismatch", f"the call sent {n_frames} 'frames' but step went from {since} "
                                f"to {req.step}, which needs {want}: {rule}, the last observation being "
                                "'image'", 422)
        if not n_frames and want:
            return FRAMES_WARNING.format(since=since, step=req.step, n=want)
        return None

    # ------------------------------------------------------------------ batching
    def pending(self) -> int:
        """Requests queued for a policy call (not the ones of the call now running)."""
        with self._cond:
            return len(self._queue)

    def batch_log(self) -> list[BatchRecord]:
        """The latest policy calls (up to 1024) as the batcher formed them, oldest first."""
        with self._cond:
            return list(self._batches)

    def plan(self, req: PlanRequest, image: np.ndarray, frames: list[np.ndarray] | None = None) -> PlanResponse:
        """Plan one request; it runs in the next batched policy call. ``frames``: the observations after
        each action executed since the session's previous call except the last (``image``), oldest
        first. A call that fails (bad frame count, the policy raises) leaves the session as it was."""
        image = exact_erp(image)  # W = 2H +- 1 is accepted and resized to exactly 2:1
        stored_frames = [resize(f, *self.history_size) for f in (frames or ())]
        item = _Pending(req, image, resize(image, *self.history_size), time.monotonic(), frames=stored_frames)
        with self._cond:
            self._queue.append(item)
            self._cond.notify_all()  # a leader waiting for its batch to fill sees this one
            while not item.done and self._leading:
                self._cond.wait()
            lead = not item.done
            if lead:
                self._leading = True
        if lead:
            self._lead(item)
        if item.error is not None:
            raise item.error
        assert item.response is not None
        return item.response

    def _lead(self, own: _Pending) -> None:
        """Form and run batches until ``own`` is answered, then hand the lead to a waiting request."""
        try:
            while True:
                with self._cond:
                    if own.done:
                        return
                    batch, closed, waited = self._form_batch()
                    self._queue = [p for p in self._queue if all(p is not b for b in batch)]
                    left = len(self._queue)
                try:
                    self._run_batch(batch, closed, waited, left)
                except Exception as exc:  # a server bug: these requests answer 500, the rest go on
                    log.exception("batched plan failed")
                    for p in batch:
                        if p.response is None and p.error is None:
                            p.error = exc
                finally:  # never leave a request waiting forever (even on KeyboardInterrupt)
                    with self._cond:
                        for p in batch:
                            if p.response is None and p.error is None:
                                p.error = RuntimeError("the policy call was interrupted")
                            p.done = True
                        self._cond.notify_all()
        finally:
            with self._cond:
                self._leading = False
                self._cond.notify_all()

    def _eligible(self) -> list[_Pending]:
        """The next batch from the queue: arrival order, one request per session, at most max_batch."""
        seen: set[str] = set()
        out: list[_Pending] = []
        for p in self._queue:
            if p.req.session in seen:
                continue  # a session's next request plans on the state its previous one leaves
            seen.add(p.req.session)
            out.append(p)
            if len(out) >= self.max_batch:
                break
        return out

    def _form_batch(self) -> tuple[list[_Pending], str, float]:
        """Under ``_cond``: wait until max_batch requests are eligible or batch_wait_ms has passed since
        the first queued request arrived (requests queued behind a running call start at once)."""
        deadline = self._queue[0].arrived + self.batch_wait_s
        while True:
            batch = self._eligible()
            if len(batch) >= self.max_batch:
                closed = "full"
                break
            left = deadline - time.monotonic()
            if left <= 0:
                closed = "wait"
                break
            self._cond.wait(left)
        return batch, closed, time.monotonic() - self._queue[0].arrived

    # ------------------------------------------------------------------ planning
    def _run_batch(self, batch: list[_Pending], closed: str, waited: float, left: int) -> None:
        ready: list[tuple[_Pending, Session, PolicyInput]] = []
        for p in batch:
            try:  # against the state the previous batch committed
                sess, warning = self._session_for(p.req, len(p.frames))
            except ProtocolError as exc:  # this request's inputs are bad: it alone is refused
                p.error = exc
                continue
            p.warnings = [warning] if warning else []
            # the call works on a copy of the history (frame references, no pixel copies)
            history = ListHistory(list(sess.history.frames), sess.history.offset)
            if not p.req.reset and p.req.step == sess.step and history.frames:
                history.frames[-1] = p.stored  # nothing executed since: the newer view of the same step
            else:
                for f in p.frames:
                    history.append(f, keep=self.keep)
                history.append(p.stored, keep=self.keep)
            inp = PolicyInput(instruction=sess.instruction, step=p.req.step, observation=p.image,
                              history=history, episode_id=sess.episode.episode_id, state=None)
            ready.append((p, sess, inp))
        if not ready:
            return
        with self._cond:
            self._batches.append(BatchRecord(tuple(p.req.session for p, _, _ in ready), closed, waited, left))
        done: list[tuple[_Pending, Any, float, int]] = []
        with self._model_lock:
            for (p, sess, inp), (plan, latency) in zip(ready, self._call_policy(ready)):
                if isinstance(plan, BaseException):
                    p.error = plan  # this session stays as it was
                    continue
                call = sess.calls
                sess.history, sess.step = inp.history, p.req.step  # commit only after the policy answered
                sess.calls += 1
                sess.last_used = time.monotonic()
                if p.req.reset:
                    self._install(p.req.session, sess)
                done.append((p, plan, latency, call))
        for p, plan, latency, call in done:
            try:
                p.response = self._response(p.req, plan, latency, call, p.warnings)
            except Exception as exc:  # noqa: BLE001 - e.g. a plan that breaks the wire format: this request only
                p.error = exc

    def _reset_for(self, p: _Pending, sess: Session) -> None:
        if p.req.reset:  # this session's new trial only: other sessions keep their state
            self.policy.reset(episode=sess.episode, sim=None)

    def _call_policy(self, ready: list[tuple[_Pending, Session, PolicyInput]]) -> list[tuple[Any, float]]:
        """(plan or the exception it raised, seconds from the call's start) per sample, in order."""
        t0 = time.perf_counter()
        batched = getattr(self.policy, "plan_batch", None)
        if batched is not None and len(ready) > 1:
            for p, sess, _ in ready:
                self._reset_for(p, sess)
            try:
                plans = list(batched([inp for _, _, inp in ready]))
                if len(plans) != len(ready):
                    raise RuntimeError(f"plan_batch returned {len(plans)} plans for {len(ready)} inputs")
            except Exception as exc:  # noqa: BLE001 - retried one sample at a time below
                log.warning("batched policy call of %d sessions failed (%s: %s); retrying each alone",
                            len(ready), type(exc).__name__, exc)
            else:
                latency = time.perf_counter() - t0
                return [(plan, latency) for plan in plans]
        out: list[tuple[Any, float]] = []
        for p, sess, inp in ready:  # one call per sample (policies without plan_batch, a lone request)
            try:
                self._reset_for(p, sess)
                out.append((self.policy.plan(inp), time.perf_counter() - t0))
            except Exception as exc:  # noqa: BLE001 - this sample answers 500, the others go on
                out.append((exc, time.perf_counter() - t0))
        return out

    def _response(self, req: PlanRequest, plan: Any, latency: float, call: int,
                  warnings: list[str] | None = None) -> PlanResponse:
        u = [float(x) for x in np.asarray(plan.uncertainty, dtype=np.float64)]
        e = truncate_at_stop(plan.actions, self.strategy.select(u, key=(req.session, call)))
        wire_u = [min(x, MAX_WIRE_UNCERTAINTY) if not math.isnan(x) else MAX_WIRE_UNCERTAINTY for x in u]
        return PlanResponse(actions=list(plan.actions), uncertainty=wire_u, execute=int(e),
                            latency_s=float(latency), model=self.model_id, session=req.session,
                            warnings=list(warnings) if warnings else None)

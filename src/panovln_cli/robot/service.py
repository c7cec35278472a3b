"""The framework-free core of the policy server: sessions, history, serialised model calls and
the execution strategy. ``server.py`` puts HTTP around it; tests drive it directly too."""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..cge import ExecutionStrategy, make_strategy, truncate_at_stop
from ..erp import resize
from ..policy.base import ListHistory, PolicyInput
from .protocol import PlanRequest, PlanResponse, ProtocolError, exact_erp

# u_i = -log q_i(a) is +inf when q_i(a) = 0; strict JSON has no infinity, so it travels capped
# (any cap far above the CGE budget gives the same E).
MAX_WIRE_UNCERTAINTY = 1e6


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


@dataclass
class Session:
    instruction: str
    episode: SessionEpisode | None = None
    history: ListHistory = field(default_factory=ListHistory)
    step: int = 0
    calls: int = 0
    last_used: float = field(default_factory=time.monotonic)


class PlanService:
    """Holds one loaded policy and the per-session frame histories; one model call at a time."""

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
        self._sessions: OrderedDict[str, Session] = OrderedDict()
        self._trials = itertools.count(1)
        self._model_lock = threading.Lock()  # serialises policy calls (one GPU, one model)
        self._sessions_lock = threading.Lock()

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

    def _session_for(self, req: PlanRequest) -> Session:
        """The session this call plans in; a reset builds a new one that is installed only on success."""
        with self._sessions_lock:
            if req.reset:
                episode = SessionEpisode(f"{req.session}#{next(self._trials)}", req.instruction)
                return Session(req.instruction, episode=episode, step=req.step)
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
            self._sessions.move_to_end(req.session)
            return sess

    # ------------------------------------------------------------------ planning
    def plan(self, req: PlanRequest, image: np.ndarray) -> PlanResponse:
        """One policy call. A call that fails (the policy raises) leaves the session as it was."""
        image = exact_erp(image)  # W = 2H +- 1 is accepted and resized to exactly 2:1
        sess = self._session_for(req)
        stored = resize(image, *self.history_size)
        with self._model_lock:
            if req.reset:  # this session's new trial only: other sessions keep their state
                self.policy.reset(episode=sess.episode, sim=None)
            # the call works on a copy of the history (frame references, no pixel copies)
            history = ListHistory(list(sess.history.frames), sess.history.offset)
            history.append(stored, keep=self.keep)
            inp = PolicyInput(instruction=sess.instruction, step=req.step, observation=image,
                              history=history, episode_id=sess.episode.episode_id, state=None)
            t0 = time.perf_counter()
            plan = self.policy.plan(inp)
            latency = time.perf_counter() - t0
            call = sess.calls
            sess.history, sess.step = history, req.step  # commit only after the policy answered
            sess.calls += 1
            sess.last_used = time.monotonic()
            if req.reset:
                self._install(req.session, sess)
        u = [float(x) for x in np.asarray(plan.uncertainty, dtype=np.float64)]
        e = truncate_at_stop(plan.actions, self.strategy.select(u, key=(req.session, call)))
        wire_u = [min(x, MAX_WIRE_UNCERTAINTY) if not math.isnan(x) else MAX_WIRE_UNCERTAINTY for x in u]
        return PlanResponse(actions=list(plan.actions), uncertainty=wire_u, execute=int(e),
                            latency_s=float(latency), model=self.model_id, session=req.session)

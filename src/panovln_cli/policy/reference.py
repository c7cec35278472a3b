"""Reference policies for testing and baselines: ``oracle``, ``random``, ``forward``.

All three implement the :class:`~panovln_cli.policy.base.Policy` protocol and plan H actions with a
distribution per position, so every execution strategy (CGE, fixed-k, random) applies to them.

* ``oracle``: follows the shortest path to the goal (``sim/follower.py``) and stops within
  ``eval.oracle_stop_radius_m`` of it; each plan is the follower's next H actions, rolled out on
  the simulator from the current pose (which is then restored); confidence 1, so CGE executes the
  whole plan. It never looks at the observation.
* ``random``: actions drawn i.i.d. from ``RANDOM_ACTION_PROBS`` (stop, forward, left, right), the
  usual VLN-CE random baseline with R2R-like action frequencies; ``q`` is that distribution, so
  uncertainty is honest. Seeded per (seed, episode, call): sharded and resumed runs agree.
* ``forward``: always forward; it plans a ``stop`` exactly at the last action the step limit
  allows, so every episode ends with a stop call at ``eval.max_steps`` (or earlier after
  ``eval.forward_max_steps`` forward actions when that is set). Confidence 1.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from typing import Any

import numpy as np

from ..actions import ACTIONS, FORWARD, STOP
from .base import Plan, PolicyInput, one_hot_plan

RANDOM_ACTION_PROBS = (0.02, 0.68, 0.15, 0.15)  # stop, forward, left, right


def _horizon(cfg: Any, horizon: int | None) -> int:
    if horizon is not None:
        return int(horizon)
    return int(cfg.policy.horizon) if cfg is not None else 18


class OraclePolicy:
    """Shortest-path follower toward the goal, planned H actions ahead; confidence 1."""

    name = "oracle"
    needs_observation = False

    def __init__(self, cfg: Any = None, *, horizon: int | None = None, stop_radius_m: float | None = None,
                 follower_factory: Callable[..., Any] | None = None, **_: Any):
        self.horizon = _horizon(cfg, horizon)
        self.stop_radius_m = float(stop_radius_m if stop_radius_m is not None
                                   else (cfg.eval.oracle_stop_radius_m if cfg is not None else 0.5))
        self._factory = follower_factory
        self._sim = None
        self._follower = None
        self._goal: np.ndarray | None = None

    def reset(self, episode: Any = None, sim: Any = None) -> None:
        if sim is None or episode is None:
            raise ValueError("the oracle policy needs the episode and the simulator")
        if sim is not self._sim or self._follower is None:
            self._sim = sim
            self._follower = self._make_follower(sim)
        self._goal = np.asarray(episode.goal_position, dtype=np.float64)

    def _make_follower(self, sim: Any) -> Any:
        if self._factory is not None:
            return self._factory(sim, goal_radius=self.stop_radius_m)
        from ..sim.follower import ShortestPathFollower

        return ShortestPathFollower(sim, goal_radius=self.stop_radius_m)

    def plan(self, inp: PolicyInput) -> Plan:
        sim, fol = self._sim, self._follower
        if sim is None or fol is None or self._goal is None:
            raise RuntimeError("OraclePolicy.plan called before reset(episode, sim)")
        start = sim.get_state()
        ids: list[int] = []
        try:
            for _ in range(self.horizon):
                a = int(fol.next_action(self._goal, sim.get_state()))
                ids.append(a)
                if a == STOP:
                    break
                sim.step(a)
        finally:
            sim.set_state(start)
        ids += [STOP] * (self.horizon - len(ids))
        return one_hot_plan(ids, 1.0)


class RandomPolicy:
    """I.i.d. actions from ``RANDOM_ACTION_PROBS``, seeded per (seed, episode, call)."""

    name = "random"
    needs_observation = False

    def __init__(self, cfg: Any = None, *, horizon: int | None = None, seed: int | None = None,
                 probs: tuple[float, ...] = RANDOM_ACTION_PROBS, **_: Any):
        self.horizon = _horizon(cfg, horizon)
        self.seed = int(seed if seed is not None else (cfg.eval.seed if cfg is not None else 0))
        p = np.asarray(probs, dtype=np.float64)
        if p.shape != (len(ACTIONS),) or np.any(p < 0) or p.sum() <= 0:
            raise ValueError(f"probs must be {len(ACTIONS)} non-negative numbers")
        self.probs = p / p.sum()
        self._episode = ""
        self._call = 0

    def reset(self, episode: Any = None, sim: Any = None) -> None:
        self._episode = str(getattr(episode, "episode_id", "")) if episode is not None else ""
        self._call = 0

    def plan(self, inp: PolicyInput) -> Plan:
        key = [self.seed & 0xFFFFFFFF, zlib.crc32(str(inp.episode_id or self._episode).encode()), self._call]
        rng = np.random.default_rng(key)
        self._call += 1
        ids = rng.choice(len(ACTIONS), size=self.horizon, p=self.probs)
        q = np.tile(self.probs, (self.horizon, 1))
        return Plan([ACTIONS[int(i)] for i in ids], q)


class ForwardPolicy:
    """Always forward; stops at the last step the limit allows (or after ``max_forward`` steps)."""

    name = "forward"
    needs_observation = False

    def __init__(self, cfg: Any = None, *, horizon: int | None = None, max_steps: int | None = None,
                 max_forward: int | None = None, **_: Any):
        self.horizon = _horizon(cfg, horizon)
        self.max_steps = int(max_steps if max_steps is not None else (cfg.eval.max_steps if cfg is not None else 500))
        fwd = max_forward if max_forward is not None else (cfg.eval.forward_max_steps if cfg is not None else None)
        # the stop itself is an action: forward for at most max_steps - 1 actions, then stop
        self.max_forward = min(int(fwd), self.max_steps - 1) if fwd is not None else self.max_steps - 1

    def reset(self, episode: Any = None, sim: Any = None) -> None:
        pass

    def plan(self, inp: PolicyInput) -> Plan:
        left = max(self.max_forward - int(inp.step), 0)
        ids = [FORWARD] * min(left, self.horizon)
        ids += [STOP] * (self.horizon - len(ids))
        return one_hot_plan(ids, 1.0)

"""The episode loop (issue 4 §2): reset → observe → plan → the strategy picks E → execute → …

Poses are recorded at every step; observations are rendered only where they are used (the current
frame at each replan when the policy looks at it, history frames when the policy samples them
through :class:`SimFrameHistory`). With ``eval.render_on_demand: false`` the observation is
rendered after every step instead (what a habitat-lab style environment does), for comparison.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..cge import ExecutionStrategy, truncate_at_stop
from ..metrics.nav import episode_metrics
from ..policy.actions import STOP
from ..policy.base import Policy, PolicyInput
from .records import make_record

EMPTY_FRAME = np.zeros((0, 0, 3), dtype=np.uint8)  # observation of policies that do not look


class SimFrameHistory:
    """FrameHistory over recorded poses: frame ``i`` is rendered on first use, the last few cached."""

    def __init__(self, render: Callable[[Any], np.ndarray], states: list, cache_size: int = 16):
        self._render = render
        self._states = states  # shared with the runner: grows as the agent moves
        self._cache: OrderedDict[int, np.ndarray] = OrderedDict()
        self.cache_size = max(int(cache_size), 1)
        self.renders = 0

    def __len__(self) -> int:
        return len(self._states)

    def put(self, index: int, frame: np.ndarray) -> None:
        self._cache[index] = frame
        self._cache.move_to_end(index)
        while len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)

    def frame(self, index: int) -> np.ndarray:
        n = len(self._states)
        if index < 0:
            index += n
        if not 0 <= index < n:
            raise IndexError(f"history frame {index} outside 0..{n - 1}")
        if index in self._cache:
            self._cache.move_to_end(index)
            return self._cache[index]
        frame = self._render(self._states[index])
        self.renders += 1
        self.put(index, frame)
        return frame


class EpisodeRunner:
    """Runs episodes of one policy with one execution strategy on one simulator."""

    def __init__(self, sim: Any, policy: Policy, strategy: ExecutionStrategy, cfg: Any):
        self.sim = sim
        self.policy = policy
        self.strategy = strategy
        self.cfg = cfg
        self.max_steps = int(cfg.eval.max_steps)
        self.on_demand = bool(cfg.eval.render_on_demand)
        self.render_s = 0.0

    # -- observations ----------------------------------------------------------------------------
    def render(self, state: Any) -> np.ndarray:
        t0 = time.perf_counter()
        pc, sc = self.cfg.policy, self.cfg.sim
        if pc.observation == "perspective":
            obs = self.sim.render_perspective(pc.perspective_hfov_deg, sc.perspective_width, sc.perspective_height,
                                              depth=False, state=state)
        else:
            obs = self.sim.render_erp(sc.erp_height, depth=False, state=state)
        self.render_s += time.perf_counter() - t0
        return obs.rgb

    def render_depth(self, state: Any) -> np.ndarray:
        """The range panorama at ``state`` (policies whose geometry encoder is ``depth``)."""
        t0 = time.perf_counter()
        obs = self.sim.render_erp(self.cfg.sim.erp_height, depth=True, state=state)
        self.render_s += time.perf_counter() - t0
        return obs.depth

    # -- one episode -----------------------------------------------------------------------------
    def _goal_target(self, episode: Any) -> Any:
        goals = [np.asarray(g.position, dtype=np.float64) for g in episode.goals]
        return goals[0] if len(goals) == 1 else goals

    def run(self, episode: Any) -> dict:
        sim, policy = self.sim, self.policy
        t_start = time.perf_counter()
        self.render_s = 0.0
        if sim.scene_id != episode.scene_id:
            sim.load_scene(episode.scene_id)
        state = sim.reset(episode.start_position, episode.start_rotation)
        policy.reset(episode=episode, sim=sim)
        goal = self._goal_target(episode)
        states = [state]
        geo = [float(sim.geodesic_distance(state.position, goal))]
        actions: list[int] = []
        plans: list[dict] = []
        collisions = 0
        cache = self.cfg.eval.history_cache_frames
        if not self.on_demand:
            cache = max(cache, int(self.cfg.policy.history_window) + 1)
        history = SimFrameHistory(self.render, states, cache)
        eager = not self.on_demand
        if eager:
            history.put(0, self.render(state))
            history.renders += 1
        stopped = False
        call = 0
        needs_depth = bool(getattr(policy, "needs_depth", False))
        while not stopped and len(actions) < self.max_steps:
            if policy.needs_observation or eager:
                obs = history.frame(len(states) - 1)
            else:
                obs = EMPTY_FRAME
            inp = PolicyInput(instruction=episode.instruction_text, step=len(actions), observation=obs,
                              history=history, episode_id=str(episode.episode_id), state=states[-1],
                              depth=self.render_depth(states[-1]) if needs_depth else None)
            t0 = time.perf_counter()
            plan = policy.plan(inp)
            latency = plan.latency_s if plan.latency_s > 0 else time.perf_counter() - t0
            u = plan.uncertainty
            chosen = int(self.strategy.select(u, key=(str(episode.episode_id), call)))
            n = truncate_at_stop(plan.actions, chosen)
            n = min(n, self.max_steps - len(actions))
            executed = 0
            for a in plan.ids[:n]:
                res = sim.step(int(a))
                executed += 1
                actions.append(int(a))
                collisions += int(bool(res.collided))
                states.append(res.state)
                geo.append(float(sim.geodesic_distance(res.state.position, goal)))
                if eager:
                    history.put(len(states) - 1, self.render(res.state))
                    history.renders += 1
                if a == STOP:
                    stopped = True
                    break
            plans.append({"step": len(actions) - executed, "actions": list(plan.actions),
                          "uncertainty": [float(x) for x in u], "selected": chosen, "executed": executed,
                          "latency_s": float(latency)})
            call += 1
        positions = [np.asarray(s.position, dtype=np.float64) for s in states]
        metrics = episode_metrics(positions, geo, episode.reference_locations, stopped, actions=actions, plans=plans,
                                  success_distance=self.cfg.eval.success_distance_m, dtw=self.cfg.eval.dtw)
        return make_record(
            episode=episode, positions=positions, rotations=[np.asarray(s.rotation) for s in states],
            geodesic_to_goal=geo, actions=actions, stop_called=stopped, plans=plans, metrics=metrics,
            extra={"collisions": collisions, "renders": history.renders, "render_s": self.render_s,
                   "elapsed_s": time.perf_counter() - t_start, "policy": policy.name,
                   "strategy": self.strategy.name},
        )


def run_episodes(runner: EpisodeRunner, episodes: Sequence[Any], write: Callable[[dict], None],
                 progress: Callable[[dict], None] | None = None) -> int:
    """Run ``episodes`` in order, handing each record to ``write`` as soon as it is finished."""
    n = 0
    for ep in episodes:
        rec = runner.run(ep)
        write(rec)
        n += 1
        if progress is not None:
            progress(rec)
    return n

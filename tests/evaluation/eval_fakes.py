"""A tiny open-plane Simulator for evaluation tests (geodesic = straight-line distance)."""

from __future__ import annotations

import math

import numpy as np

from panovln_cli.bench.format import Episode, Goal
from panovln_cli.erp import heading_to_quat
from panovln_cli.sim.base import AgentState, Observation, StepResult, TopDownMap


class PlaneSim:
    """Flat floor, no walls; points with y > 5 are unreachable (geodesic inf)."""

    name = "plane"

    def __init__(self, *_, step_m: float = 0.25, turn_deg: float = 15.0, **__):
        self.step_m, self.turn = step_m, math.radians(turn_deg)
        self._scene = None
        self.loads = 0
        self.renders = 0
        self._state = AgentState.from_heading([0, 0, 0], 0.0)
        self.closed = False

    def load_scene(self, scene_id):
        self._scene = scene_id
        self.loads += 1

    @property
    def scene_id(self):
        return self._scene

    def reset(self, position, rotation):
        self._state = AgentState(np.asarray(position, float), np.asarray(rotation, float))
        return self._state

    def step(self, action):
        s = self._state
        if action == 1:
            h = s.heading
            d = np.array([-math.sin(h), 0.0, -math.cos(h)]) * self.step_m
            self._state = AgentState(s.position + d, s.rotation)
        elif action in (2, 3):
            h = s.heading + (self.turn if action == 2 else -self.turn)
            self._state = AgentState(s.position.copy(), heading_to_quat(h))
        return StepResult(self._state, False, action == 0)

    def get_state(self):
        return self._state

    def set_state(self, state):
        self._state = state

    def render_erp(self, height=None, *, depth=True, state=None):
        self.renders += 1
        h = height or 8
        d = np.full((h, 2 * h), 2.0 + float(state.position[0]) if state is not None else 2.0, np.float32) \
            if depth else None
        return Observation(np.zeros((h, 2 * h, 3), np.uint8), d, "erp")

    def render_perspective(self, hfov_deg=90.0, width=8, height=6, *, depth=True, state=None):
        self.renders += 1
        return Observation(np.zeros((height, width, 3), np.uint8), None, "perspective", hfov_deg)

    def geodesic_distance(self, a, b):
        pts = np.atleast_2d(np.asarray(b, float))
        a = np.asarray(a, float)
        d = [math.inf if p[1] > 5 else math.hypot(p[0] - a[0], p[2] - a[2]) for p in pts]
        return min(d)

    def is_navigable(self, p):
        return p[1] <= 5

    def sample_navigable_point(self, rng):
        return np.array([rng.uniform(-5, 5), 0.0, rng.uniform(-5, 5)])

    def shortest_path(self, a, b):
        if np.asarray(b)[1] > 5:
            return []
        return [np.asarray(a, float), np.asarray(b, float)]

    def topdown_map(self):
        return TopDownMap(np.ones((4, 4), bool), (0.0, 0.0), 1.0)

    def close(self):
        self.closed = True


def make_episode(eid, scene="s1", goal=(0.0, 0.0, -6.0), start=(0.0, 0.0, 0.0), heading=0.0):
    goal = np.asarray(goal, float)
    start = np.asarray(start, float)
    n = 10
    ref = [start + (goal - start) * i / n for i in range(n + 1)]
    return Episode(episode_id=str(eid), scene_id=scene, start_position=start,
                   start_rotation=heading_to_quat(heading), goals=[Goal(goal, 3.0)],
                   instruction_text=f"walk to goal {eid}", reference_path=ref,
                   geodesic_distance=float(np.linalg.norm(goal - start)))


def episodes(n=6):
    out = []
    for i in range(n):
        ang = 2 * math.pi * i / n
        goal = (6 * math.sin(ang), 0.0, -6 * math.cos(ang))
        out.append(make_episode(i, scene=f"s{i % 3}", goal=goal, heading=0.3 * i))
    return out


def patch_evaluation(monkeypatch, eps, sim_factory=PlaneSim):
    """Make ``evaluate`` read ``eps`` (honouring ``bench.episodes``) and build ``sim_factory()`` simulators."""
    from panovln_cli.evaluation import evaluate as ev

    monkeypatch.setattr(ev, "load_episodes",
                        lambda cfg, progress=None, build=True: (eps[: cfg.bench.episodes or None], None))
    monkeypatch.setattr(ev, "build_simulator", lambda sim_cfg, scenes_dir: sim_factory())
    # worker processes cannot see these in-process fakes: run in this process whatever eval.workers says
    monkeypatch.setattr(ev, "local_workers", lambda cfg, world: 1)
    return eps

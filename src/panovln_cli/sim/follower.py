"""Greedy shortest-path follower over any :class:`~panovln_cli.sim.base.Simulator`.

:class:`ShortestPathFollower` looks at the simulator's shortest path from the current pose to the
goal (re-planned every step, so the first waypoint is the first corner not in straight sight),
turns toward it when the heading error exceeds half a turn (±7.5° for 15° turns) and moves
forward otherwise. Hysteresis: while the agent still faces the heading its last turn chose, turning
back the other way needs an error above a full turn (a target between two headings of the 15° grid
would otherwise make it dither F-L-F-R-F-L…, an expert no policy can imitate). On backends that can
preview a move, a forward step that would make no progress starts a one-way detour turn until a
step does. It stops when the geodesic distance to the goal is within ``goal_radius``,
when no step can bring it closer (the goal is off the walkable area), or when the goal is
unreachable. :func:`shortest_path_actions` rolls it out into VLN-CE style ground truth (the
locations after reset and after every action, ending with STOP); :func:`follow_waypoints` walks
a given route through each waypoint in order. Everything is deterministic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..actions import FORWARD, LEFT, RIGHT, STOP
from .base import AgentState

DEFAULT_GOAL_RADIUS_M = 0.25
WAYPOINT_RADIUS_M = 0.35  # intermediate waypoints of a route count as passed within this distance
MAX_STEPS = 500


def _cfg_value(sim: Any, name: str, default: float) -> float:
    cfg = getattr(sim, "cfg", None)
    return float(getattr(cfg, name, default)) if cfg is not None else default


def heading_towards(src: Sequence[float], dst: Sequence[float]) -> float:
    """Heading (left positive, 0 = -Z) that faces ``dst`` from ``src`` in the XZ plane."""
    dx, dz = float(dst[0]) - float(src[0]), float(dst[2]) - float(src[2])
    return math.atan2(-dx, -dz)


class ShortestPathFollower:
    def __init__(self, sim: Any, goal_radius: float = DEFAULT_GOAL_RADIUS_M, *,
                 turn_angle_deg: float | None = None, forward_step_m: float | None = None):
        self.sim = sim
        self.goal_radius = float(goal_radius)
        self.turn = math.radians(turn_angle_deg if turn_angle_deg is not None
                                 else _cfg_value(sim, "turn_angle_deg", 15.0))
        self.step_m = forward_step_m if forward_step_m is not None else _cfg_value(sim, "forward_step_m", 0.25)
        self._detour: tuple | None = None  # (goal key, turn action, turns so far) while blocked
        self._turned: tuple[float, int] | None = None  # (heading after the last turn, that turn)

    def next_action(self, goal: Sequence[float], state: AgentState | None = None,
                    radius: float | None = None) -> int:
        st = state if state is not None else self.sim.get_state()
        pos = np.asarray(st.position, dtype=np.float64)
        goal = np.asarray(goal, dtype=np.float64)
        r = self.goal_radius if radius is None else float(radius)
        d = self.sim.geodesic_distance(pos, goal)
        if not math.isfinite(d) or d <= r:
            return STOP
        path = self.sim.shortest_path(pos, goal)
        if len(path) < 2:
            return STOP
        last = np.asarray(path[-1], dtype=np.float64)
        if math.hypot(last[0] - pos[0], last[2] - pos[2]) < 0.5 * self.step_m and \
                math.hypot(goal[0] - pos[0], goal[2] - pos[2]) >= r:
            return STOP  # at the reachable point nearest to an off-grid goal: no step gets closer
        # aim at the first waypoint at least half a step away (a corner right next to the agent
        # would make it overshoot), else at the first one that is not where the agent stands
        far = [p for p in path[1:] if math.hypot(p[0] - pos[0], p[2] - pos[2]) > 0.5 * self.step_m]
        near = [p for p in path[1:] if math.hypot(p[0] - pos[0], p[2] - pos[2]) > 1e-3]
        if not near:
            return STOP
        target = far[0] if far else near[0]
        err = math.remainder(heading_towards(pos, target) - st.heading, 2 * math.pi)
        key = (round(float(goal[0]), 4), round(float(goal[2]), 4))
        detour = self._detour if self._detour is not None and self._detour[0] == key else None
        if detour is None and abs(err) > 0.5 * self.turn + 1e-9:
            want = LEFT if err > 0 else RIGHT
            if not self._undoes_last_turn(want, st.heading, err):
                self._turned = (st.heading + (self.turn if want == LEFT else -self.turn), want)
                return want
        if self._forward_progresses(pos, st.heading, goal, d):
            self._detour = None
            return FORWARD
        # blocked: keep turning one way until a forward step makes progress (no left-right dithering)
        if detour is None:
            alt = near[0] if target is not near[0] else (far[1] if len(far) > 1 else None)
            e2 = math.remainder(heading_towards(pos, alt) - st.heading, 2 * math.pi) if alt is not None else err
            detour = (key, LEFT if e2 >= 0 else RIGHT, 0)
        if detour[2] >= round(2 * math.pi / self.turn):
            self._detour = None
            return STOP  # no heading makes progress: stuck
        self._detour = (key, detour[1], detour[2] + 1)
        return detour[1]

    def _undoes_last_turn(self, want: int, heading: float, err: float) -> bool:
        """Hysteresis: the agent still faces the heading of its last turn, ``want`` turns back and the
        error is within a full turn (then going forward is as good; beyond it, turn)."""
        if self._turned is None or self._turned[1] == want or abs(err) > self.turn + 1e-9:
            return False
        return abs(math.remainder(heading - self._turned[0], 2 * math.pi)) < 1e-4

    def _forward_progresses(self, pos: np.ndarray, heading: float, goal: np.ndarray, d: float) -> bool:
        """Whether a forward step gets geodesically closer (only for backends that can preview a move)."""
        try_move = getattr(self.sim, "try_move", None)
        if try_move is None:
            return True
        new, _ = try_move(pos, heading)
        return bool(self.sim.geodesic_distance(new, goal) < d - 1e-3)


def _rollout(sim: Any, follower: ShortestPathFollower, goals: list[tuple[np.ndarray, float]],
             start_state: AgentState, max_steps: int):
    sim.set_state(start_state)
    actions: list[int] = []
    locations = [np.asarray(sim.get_state().position, dtype=np.float64).copy()]
    gi = 0
    recent: list[tuple] = []
    while len(actions) < max_steps - 1 and gi < len(goals):
        goal, radius = goals[gi]
        a = follower.next_action(goal, sim.get_state(), radius=radius)
        if a == STOP:
            gi += 1
            continue
        res = sim.step(a)
        actions.append(a)
        locations.append(np.asarray(res.state.position, dtype=np.float64).copy())
        key = (round(float(res.state.position[0]), 3), round(float(res.state.position[2]), 3),
               round(res.state.heading, 3), gi)
        recent.append(key)
        if len(recent) > 12:
            recent.pop(0)
        if recent.count(key) >= 3:  # going round in circles (blocked): give up on this waypoint
            gi += 1
            recent.clear()
    actions.append(STOP)
    locations.append(np.asarray(sim.get_state().position, dtype=np.float64).copy())
    return actions, locations


def shortest_path_actions(sim: Any, start_state: AgentState, goal: Sequence[float], max_steps: int = MAX_STEPS,
                          stop_radius: float = DEFAULT_GOAL_RADIUS_M):
    """Ground-truth actions from ``start_state`` to ``goal`` and the locations (after reset and after
    each action; the list ends with STOP and its location). The simulator's state is restored."""
    saved = _safe_state(sim)
    try:
        fol = ShortestPathFollower(sim, goal_radius=stop_radius)
        return _rollout(sim, fol, [(np.asarray(goal, dtype=np.float64), float(stop_radius))],
                        start_state, max_steps)
    finally:
        if saved is not None:
            sim.set_state(saved)


def follow_waypoints(sim: Any, start_state: AgentState, waypoints: Sequence[Sequence[float]],
                     max_steps: int = MAX_STEPS, stop_radius: float = DEFAULT_GOAL_RADIUS_M,
                     waypoint_radius: float = WAYPOINT_RADIUS_M):
    """Walk a route through each waypoint in order (passing within ``waypoint_radius``), stopping
    within ``stop_radius`` of the last; returns (actions, locations) like shortest_path_actions."""
    pts = [np.asarray(w, dtype=np.float64) for w in waypoints]
    if not pts:
        raise ValueError("follow_waypoints needs at least one waypoint")
    saved = _safe_state(sim)
    try:
        fol = ShortestPathFollower(sim, goal_radius=stop_radius)
        goals = [(p, float(waypoint_radius)) for p in pts[:-1]]
        goals.append((pts[-1], float(stop_radius)))
        return _rollout(sim, fol, goals, start_state, max_steps)
    finally:
        if saved is not None:
            sim.set_state(saved)


def _safe_state(sim: Any) -> AgentState | None:
    from ..errors import SimulatorError

    try:
        return sim.get_state()
    except SimulatorError:  # the agent was never placed
        return None

"""Split a route into travel, branching and arrival segments by route events (§3.3).

A route is the expert's trajectory: ``locations`` (after reset and after each action), the
``headings`` at those locations and the ``actions``. Events are the branching points (mapped to
the nearest location index) and the arrival (the last ``arrival_steps`` steps before ``stop``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..actions import LEFT, RIGHT
from ..erp import wrap_angle
from ..routes.branching import BranchingPoint

TURN_THRESHOLD_DEG = 45.0  # a heading change at least this large is described as a turn


@dataclass
class Segment:
    kind: str  # "travel" | "branching" | "arrival"
    start: int  # location index (inclusive)
    end: int  # location index (inclusive)
    branching: BranchingPoint | None = None
    turns: list[str] = field(default_factory=list)  # "left"/"right"/"around" in order


@dataclass
class RouteTrace:
    locations: np.ndarray  # (T+1, 3)
    headings: np.ndarray  # (T+1,)
    actions: list[int]

    @staticmethod
    def from_actions(locations: Sequence[Sequence[float]], start_heading: float, actions: Sequence[int],
                     turn_deg: float = 15.0) -> RouteTrace:
        h = [start_heading]
        for a in actions:
            d = math.radians(turn_deg) if a == LEFT else -math.radians(turn_deg) if a == RIGHT else 0.0
            h.append(wrap_angle(h[-1] + d))
        locs = np.asarray(locations, dtype=np.float64)
        return RouteTrace(locs, np.asarray(h[: len(locs)]), [int(a) for a in actions])


def turn_events(trace: RouteTrace, start: int, end: int, threshold_deg: float = TURN_THRESHOLD_DEG) -> list[str]:
    """Sustained heading changes between forward motions within [start, end], in order."""
    out: list[str] = []
    acc = 0.0
    for t in range(start, min(end, len(trace.actions))):
        a = trace.actions[t]
        if a == LEFT:
            acc += 1
        elif a == RIGHT:
            acc -= 1
        else:
            out.extend(_classify(acc * 15.0, threshold_deg))
            acc = 0.0
    out.extend(_classify(acc * 15.0, threshold_deg))
    return out


def _classify(deg: float, threshold: float) -> list[str]:
    if abs(deg) >= 150:
        return ["around"]
    if deg >= threshold:
        return ["left"]
    if deg <= -threshold:
        return ["right"]
    return []


def decision_span(trace: RouteTrace, bp: BranchingPoint, lead_m: float = 1.0) -> tuple[int, int]:
    """(start, at): ``at`` = route location closest to the chosen entrance; ``start`` = the last
    location before it at least ``lead_m`` away (where the choice is described from)."""
    target = bp.position
    if bp.chosen_area is not None and bp.chosen_area in bp.options and bp.portals:
        target = np.asarray(bp.portals[bp.options.index(bp.chosen_area)])
    d = np.linalg.norm((trace.locations - target)[:, [0, 2]], axis=1)
    at = int(np.argmin(d))
    start = at
    while start > 0 and d[start] < lead_m:
        start -= 1
    return start, at


def split_route(trace: RouteTrace, branching: list[BranchingPoint], *, arrival_steps: int = 8,
                branching_steps: int = 4, lead_m: float = 1.0) -> list[Segment]:
    """Travel / branching / arrival segments covering the route in order."""
    n = len(trace.locations)
    if n == 0:
        return []
    last = n - 1
    arrival_start = max(0, last - arrival_steps)
    events: list[tuple[int, int, BranchingPoint]] = []
    for bp in branching:
        s, i = decision_span(trace, bp, lead_m)
        e = min(last, i + branching_steps)
        if s >= arrival_start:
            continue
        e = min(e, arrival_start)
        if events and s <= events[-1][1]:
            continue  # overlapping decisions: keep the first
        events.append((s, e, bp))
    segs: list[Segment] = []
    cur = 0
    for s, e, bp in events:
        if s > cur:
            segs.append(Segment("travel", cur, s, turns=turn_events(trace, cur, s)))
        segs.append(Segment("branching", s, e, branching=bp, turns=turn_events(trace, s, e)))
        cur = e
    if arrival_start > cur:
        segs.append(Segment("travel", cur, arrival_start, turns=turn_events(trace, cur, arrival_start)))
        cur = arrival_start
    segs.append(Segment("arrival", cur, last, turns=turn_events(trace, cur, last)))
    return segs


def relative_direction(position: Sequence[float], heading: float, target: Sequence[float]) -> str:
    """'left' / 'right' / 'ahead' / 'behind' of ``target`` for an agent at ``position`` with ``heading``."""
    dx, dz = target[0] - position[0], target[2] - position[2]
    bearing = math.atan2(-dx, -dz)  # world heading that faces the target
    rel = math.degrees(wrap_angle(bearing - heading))  # > 0: to the left
    if abs(rel) <= 30:
        return "ahead"
    if abs(rel) >= 135:
        return "behind"
    return "left" if rel > 0 else "right"

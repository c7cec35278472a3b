"""Branching points (§3.3): a point with at least two visible, traversable paths to different areas,
excluding the incoming path.

For a route point ``p`` in area ``A`` the candidate paths are the portals of ``A`` (doorways,
corridor openings) to other areas. A candidate counts when

* it is *visible*: a line of sight from the camera at ``p`` to the portal centre at camera height
  (mesh ray casting when the simulator offers it, else a straight walkable line on the grid), and
* it is *traversable*: the walkable (geodesic) distance from ``p`` to it is finite and within range,

and it does not lead back to the area the route came from. Only exits within ``DECISION_RANGE_M``
are a choice at that place; route samples within ``MERGE_M`` of the previous branching point that
share one of its options are the same decision place.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .areas import AreaMap, Portal

DECISION_RANGE_M = 3.5  # exits farther than this from the agent are not a choice *here*
MERGE_M = 3.0  # route samples closer than this that share an option are one decision place

VisibleFn = Callable[[np.ndarray, np.ndarray], bool]  # (from world xyz, to world xyz) -> visible
GeodesicFn = Callable[[np.ndarray, np.ndarray], float]


@dataclass(frozen=True)
class GridFrame:
    """World <-> grid mapping of a top-down mask (row grows with +Z, col with +X)."""

    origin_xz: tuple[float, float]
    cell_m: float
    floor_y: float = 0.0

    def to_rc(self, p: Sequence[float]) -> tuple[int, int]:
        return (int(math.floor((p[2] - self.origin_xz[1]) / self.cell_m)),
                int(math.floor((p[0] - self.origin_xz[0]) / self.cell_m)))

    def to_world(self, rc: Sequence[float], y: float | None = None) -> np.ndarray:
        return np.array([self.origin_xz[0] + (rc[1] + 0.5) * self.cell_m,
                         self.floor_y if y is None else y,
                         self.origin_xz[1] + (rc[0] + 0.5) * self.cell_m])


@dataclass
class BranchingPoint:
    index: int  # index of the route sample where the choice is seen (first of its run)
    position: np.ndarray
    area: int
    chosen_area: int | None  # the area the route goes to next
    options: list[int]  # visible, traversable areas (excl. the incoming one), incl. the chosen one
    portals: list[tuple[float, float, float]] = field(default_factory=list)  # world xyz per option

    @property
    def alternatives(self) -> list[int]:
        return [a for a in self.options if a != self.chosen_area]


def grid_line_of_sight(mask: np.ndarray, rc0: Sequence[float], rc1: Sequence[float]) -> bool:
    """True when every grid cell on the straight segment between two cells is walkable."""
    r0, c0 = float(rc0[0]), float(rc0[1])
    r1, c1 = float(rc1[0]), float(rc1[1])
    n = int(max(abs(r1 - r0), abs(c1 - c0)) * 2) + 2
    rs = np.rint(np.linspace(r0, r1, n)).astype(int)
    cs = np.rint(np.linspace(c0, c1, n)).astype(int)
    inside = (rs >= 0) & (rs < mask.shape[0]) & (cs >= 0) & (cs < mask.shape[1])
    if not inside.all():
        return False
    return bool(mask[rs, cs].all())


def resample_route(points: Sequence[Sequence[float]], spacing_m: float = 0.5) -> np.ndarray:
    """Points every ``spacing_m`` along a polyline (keeps both ends)."""
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) < 2:
        return pts.copy()
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = cum[-1]
    if total <= 0:
        return pts[:1].copy()
    s = np.append(np.arange(0.0, total, spacing_m), total)
    out = np.stack([np.interp(s, cum, pts[:, k]) for k in range(3)], axis=1)
    return out


def route_areas(am: AreaMap, frame: GridFrame, samples: np.ndarray) -> list[int]:
    """Area label of each route sample (0 where off the grid; filled from the neighbours)."""
    labs = [am.area_of_cell(*frame.to_rc(p)) for p in samples]
    last = next((a for a in labs if a), 0)
    out = []
    for a in labs:
        last = a or last
        out.append(last)
    return out


def _portal_world(p: Portal, frame: GridFrame, y: float) -> np.ndarray:
    return frame.to_world(p.centre_rc, y)


def find_branching_points(am: AreaMap, frame: GridFrame, route: Sequence[Sequence[float]], *,
                          visible: VisibleFn | None = None, geodesic: GeodesicFn | None = None,
                          camera_height_m: float = 1.25, max_range_m: float = DECISION_RANGE_M,
                          spacing_m: float = 0.5, merge_m: float = MERGE_M,
                          mask: np.ndarray | None = None) -> list[BranchingPoint]:
    """Branching points along ``route`` (world waypoints on the floor)."""
    samples = resample_route(route, spacing_m)
    if len(samples) == 0:
        return []
    areas = route_areas(am, frame, samples)
    walk = mask if mask is not None else am.labels > 0
    if visible is None:
        def visible(a: np.ndarray, b: np.ndarray) -> bool:
            return grid_line_of_sight(walk, frame.to_rc(a), frame.to_rc(b))
    out: list[BranchingPoint] = []
    incoming = 0
    for i, (p, a) in enumerate(zip(samples, areas)):
        if i > 0 and areas[i - 1] != a:
            incoming = areas[i - 1]
        nxt = next((b for b in areas[i + 1:] if b != a), None)
        eye = p + np.array([0.0, camera_height_m, 0.0])
        opts: dict[int, tuple[float, np.ndarray]] = {}
        for portal in am.portals_of(a):
            other = portal.b if portal.a == a else portal.a
            if other == incoming:
                continue
            target = _portal_world(portal, frame, p[1])
            dist = float(np.linalg.norm((target - p)[[0, 2]]))
            if dist > max_range_m:
                continue
            if not visible(eye, target + np.array([0.0, camera_height_m, 0.0])):
                continue
            if geodesic is not None:
                g = geodesic(p, target)
                if not math.isfinite(g) or g > max_range_m * 1.5:
                    continue
            if other not in opts or dist < opts[other][0]:
                opts[other] = (dist, target)
        if len(opts) < 2:
            continue
        options = sorted(opts)
        prev = out[-1] if out else None
        if prev is not None and np.linalg.norm(prev.position - p) < merge_m and set(prev.options) & set(options):
            continue  # the same decision place seen again a few steps later
        out.append(BranchingPoint(i, p.copy(), a, nxt, options,
                                  [tuple(opts[o][1].tolist()) for o in options]))
    return out


def branching_density(points: list[BranchingPoint], route_length_m: float) -> float:
    """Branching points per 10 m of route."""
    return 10.0 * len(points) / route_length_m if route_length_m > 0 else 0.0


def path_length(points: Sequence[Sequence[float]]) -> float:
    pts = np.asarray(points, dtype=np.float64)
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()) if len(pts) > 1 else 0.0


def turn_angles_deg(points: list[np.ndarray], min_seg_m: float = 0.5) -> list[float]:
    """Direction changes along a path polyline (segments shorter than ``min_seg_m`` merged)."""
    pts = [np.asarray(points[0], float)] if points else []
    for p in points[1:]:
        if np.linalg.norm((np.asarray(p) - pts[-1])[[0, 2]]) >= min_seg_m:
            pts.append(np.asarray(p, float))
    out = []
    for a, b, c in zip(pts, pts[1:], pts[2:]):
        u, v = (b - a)[[0, 2]], (c - b)[[0, 2]]
        cos = float(np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v)))
        out.append(math.degrees(math.acos(max(-1.0, min(1.0, cos)))))
    return out

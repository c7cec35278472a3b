"""Walkability grid of one floor level, geodesic fields by fast marching, shortest paths.

Build (:meth:`NavGrid.build`), for cells of ``cell_m`` (5 cm) over the scene's XZ extent:

1. a downward ray from ``floor_y + agent_height`` finds the floor; a cell has floor when the first
   surface below lies within ``max_step_height`` of ``floor_y``;
2. an upward ray from just above that floor: a back face hit (normal pointing up, i.e. the cell
   lies inside a closed solid such as a wall box) or any surface closer than the agent height
   (a table top, a low beam) blocks the cell;
3. horizontal slices between the step height and the agent height: two short rays per cell and
   slice (along +X and +Z, one cell long) find thin obstacles the vertical rays miss;
4. a Euclidean distance transform removes cells closer than ``agent_radius`` + half a cell
   (centre to centre) to any blocked cell.

Walkable cells form 8-connected components. Geodesic distance to a goal is the fast-marching
(scikit-fmm) solution of |∇T| = 1 restricted to the goal's component (cached per goal), read with
bilinear interpolation; points off the grid, off this level or unreachable give ``inf``. Points
slightly off the walkable area (within ``snap_m``) are snapped to the nearest walkable cell and
the snap offset is added, so the distance never undercuts the straight line.
Grid indexing: ``mask[row, col]``, row grows with +Z, col with +X (``TopDownMap``).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from .base import TopDownMap

INF = float("inf")
FIELD_CACHE = 64  # geodesic fields kept per grid
GOAL_INIT_CELLS = 3.0  # fast marching starts from the analytic circle of this radius (cells)
SCALAR_SEGMENT_POINTS = 64  # segment_free tests segments of up to this many points without arrays


@dataclass(frozen=True)
class GridSpec:
    cell_m: float = 0.05
    agent_radius_m: float = 0.1
    agent_height_m: float = 1.5
    max_step_height_m: float = 0.2
    snap_m: float = 1.0
    level_tolerance_m: float = 1.0
    inside_test: bool = True


@dataclass
class NavGrid:
    walkable: np.ndarray  # (R,C) bool
    floor_h: np.ndarray  # (R,C) float32, nan where there is no floor
    blocked: np.ndarray  # (R,C) bool, cells with an obstacle (before the radius dilation)
    origin_xz: tuple[float, float]
    floor_y: float
    spec: GridSpec
    build_s: float = 0.0
    _fields: OrderedDict[tuple, np.ndarray] = field(default_factory=OrderedDict, repr=False)

    def __post_init__(self) -> None:
        self.labels, self.n_components = ndimage.label(self.walkable, structure=np.ones((3, 3), bool))
        sizes = np.bincount(self.labels.ravel())
        sizes[0] = 0
        self.component_sizes = sizes
        if self.walkable.any():
            d, idx = ndimage.distance_transform_edt(~self.walkable, return_indices=True)
            self._snap_dist = d * self.spec.cell_m
            self._snap_idx = idx
        else:
            self._snap_dist = np.full(self.walkable.shape, np.inf)
            self._snap_idx = None

    # ------------------------------------------------------------------ building
    @classmethod
    def build(cls, caster, bounds: np.ndarray, floor_y: float, spec: GridSpec) -> NavGrid:
        """Cast the grid's rays against ``caster`` (see the module docstring) and label it."""
        import time

        from .navgrid_build import grid_arrays

        t0 = time.perf_counter()
        walkable, floor_h, blocked, origin = grid_arrays(caster, bounds, floor_y, spec)
        return cls(walkable=walkable, floor_h=floor_h, blocked=blocked, origin_xz=origin, floor_y=float(floor_y),
                   spec=spec, build_s=time.perf_counter() - t0)

    # ------------------------------------------------------------------ coordinates
    @property
    def shape(self) -> tuple[int, int]:
        return self.walkable.shape  # type: ignore[return-value]

    @property
    def cell_m(self) -> float:
        return self.spec.cell_m

    def to_cell(self, p) -> tuple[float, float]:
        """World point -> continuous (row, col); cell (r, c) spans [r, r+1) × [c, c+1)."""
        p = np.asarray(p, dtype=np.float64)
        return (p[..., 2] - self.origin_xz[1]) / self.cell_m, (p[..., 0] - self.origin_xz[0]) / self.cell_m

    def cell_center(self, r: int, c: int) -> np.ndarray:
        x = self.origin_xz[0] + (c + 0.5) * self.cell_m
        z = self.origin_xz[1] + (r + 0.5) * self.cell_m
        y = self.floor_h[r, c]
        return np.array([x, self.floor_y if not np.isfinite(y) else float(y), z])

    def cell_index(self, p) -> tuple[int, int] | None:
        r, c = self.to_cell(p)
        ri, ci = math.floor(r), math.floor(c)
        if 0 <= ri < self.shape[0] and 0 <= ci < self.shape[1]:
            return ri, ci
        return None

    def on_level(self, p) -> bool:
        return abs(float(np.asarray(p)[1]) - self.floor_y) <= self.spec.level_tolerance_m

    def is_walkable(self, p) -> bool:
        if not self.on_level(p):
            return False
        rc = self.cell_index(p)
        return rc is not None and bool(self.walkable[rc])

    def walkable_points(self, pts: np.ndarray) -> np.ndarray:
        """(N,3) or (N,2 as x,z) -> (N,) bool, ignoring the level."""
        pts = np.asarray(pts, dtype=np.float64)
        x, z = (pts[:, 0], pts[:, 2]) if pts.shape[1] == 3 else (pts[:, 0], pts[:, 1])
        r = np.floor((z - self.origin_xz[1]) / self.cell_m).astype(np.int64)
        c = np.floor((x - self.origin_xz[0]) / self.cell_m).astype(np.int64)
        ok = (r >= 0) & (r < self.shape[0]) & (c >= 0) & (c < self.shape[1])
        out = np.zeros(len(pts), bool)
        out[ok] = self.walkable[r[ok], c[ok]]
        return out

    def clearance_gradient(self) -> tuple[np.ndarray, np.ndarray]:
        """(d/drow, d/dcol) of the smoothed distance to the nearest non-walkable cell: it points
        from obstacles into the free space (wall normals for sliding). Cached."""
        cached = self.__dict__.get("_clear_grad")
        if cached is None:
            clear = ndimage.gaussian_filter(ndimage.distance_transform_edt(self.walkable).astype(np.float32), 1.0)
            cached = tuple(np.gradient(clear))
            self.__dict__["_clear_grad"] = cached
        return cached

    def floor_at(self, p) -> float:
        rc = self.cell_index(p)
        if rc is None or not np.isfinite(self.floor_h[rc]):
            return self.floor_y
        return float(self.floor_h[rc])

    def snap(self, p, max_m: float | None = None) -> tuple[tuple[int, int], float] | None:
        """Nearest walkable cell to ``p`` and the horizontal offset to its centre (0 if inside)."""
        if self._snap_idx is None or not self.on_level(p):
            return None
        rc = self.cell_index(p)
        if rc is None:
            return None
        if self.walkable[rc]:
            return rc, 0.0
        limit = self.spec.snap_m if max_m is None else max_m
        if self._snap_dist[rc] > limit + self.cell_m:
            return None
        r, c = int(self._snap_idx[0][rc]), int(self._snap_idx[1][rc])
        q = self.cell_center(r, c)
        off = float(math.hypot(q[0] - p[0], q[2] - p[2]))
        return ((r, c), off) if off <= limit + self.cell_m else None

    def component(self, p) -> int:
        s = self.snap(p)
        return 0 if s is None else int(self.labels[s[0]])

    def largest_component(self) -> int:
        return int(np.argmax(self.component_sizes)) if self.n_components else 0

    # ------------------------------------------------------------------ geodesics
    def _field_key(self, goal, snapped=None) -> tuple | None:
        s = self.snap(goal) if snapped is None else snapped
        if s is None:
            return None
        g = np.asarray(goal, float) if s[1] == 0 else self.cell_center(*s[0])
        return (round(float(g[0]), 4), round(float(g[2]), 4))

    def geodesic_field(self, goal: Sequence[float]) -> np.ndarray | None:
        """Geodesic distance field (R,C) float64 to ``goal`` (inf off its component); cached.

        ``None`` when the goal is not on (or within ``snap_m`` of) the walkable area."""
        import skfmm

        s = self.snap(goal)
        if s is None:
            return None
        rc, off = s
        key = self._field_key(goal, s)
        g = np.asarray(goal, float) if off == 0 else self.cell_center(*rc)
        if key in self._fields:
            self._fields.move_to_end(key)
            return self._fields[key] + off if off else self._fields[key]
        r0 = GOAL_INIT_CELLS * self.cell_m
        rows, cols = self.shape
        zc = self.origin_xz[1] + (np.arange(rows) + 0.5) * self.cell_m
        xc = self.origin_xz[0] + (np.arange(cols) + 0.5) * self.cell_m
        euclid = np.hypot(xc[None, :] - g[0], zc[:, None] - g[2])
        inside = self.labels == self.labels[rc]
        try:
            d = skfmm.distance(np.ma.MaskedArray(euclid - r0, mask=~inside), dx=self.cell_m)
            out = np.ma.filled(d.astype(np.float64), np.inf) + r0
            out = np.maximum(out, euclid)  # a geodesic never undercuts the straight line
        except (ValueError, RuntimeError):  # skfmm found no zero contour (a component of a few cells)
            out = np.where(inside, euclid, np.inf)
        out[~inside] = np.inf
        out.setflags(write=False)
        self._fields[key] = out
        while len(self._fields) > FIELD_CACHE:
            self._fields.popitem(last=False)
        return out + off if off else out

    def sample_field(self, fld: np.ndarray, p) -> float:
        """Bilinear read of a field at a world point over the finite neighbouring cells."""
        r, c = self.to_cell(p)
        r, c = float(r) - 0.5, float(c) - 0.5
        r0, c0 = math.floor(r), math.floor(c)
        fr, fc = r - r0, c - c0
        tot, wsum = 0.0, 0.0
        for dr, wr in ((0, 1 - fr), (1, fr)):
            for dc, wc in ((0, 1 - fc), (1, fc)):
                rr, cc = r0 + dr, c0 + dc
                if 0 <= rr < self.shape[0] and 0 <= cc < self.shape[1]:
                    v = fld[rr, cc]
                    w = wr * wc
                    if np.isfinite(v) and self.walkable[rr, cc] and w > 0:
                        tot += w * v
                        wsum += w
        return tot / wsum if wsum > 0 else INF

    def distance(self, a, goals) -> float:
        """Geodesic distance from ``a`` to ``goals`` (a point or a list: the nearest); inf if none."""
        g = np.asarray(goals, dtype=np.float64)
        if g.ndim == 1:
            g = g[None]
        try:
            s = self.snap(a)
            if s is None:
                return INF
            best = INF
            for goal in g:
                fld = self.geodesic_field(goal)
                if fld is None:
                    continue
                if s[1] > 0:
                    v = float(fld[s[0]]) + s[1]
                else:
                    v = self.sample_field(fld, a)
                    if not np.isfinite(v):
                        v = float(fld[s[0]])
                if np.isfinite(v):  # a geodesic never undercuts the straight line
                    v = max(v, math.hypot(float(a[0]) - goal[0], float(a[2]) - goal[2]))
                best = min(best, v)
            return float(best)
        except (ValueError, TypeError, IndexError):
            return INF

    # ------------------------------------------------------------------ segments and paths
    def segment_free(self, a, b, step: float | None = None) -> bool:
        """Whether ``n`` evenly spaced points of ``a → b`` (``step`` apart at most, half a cell by
        default) all lie on walkable cells (:meth:`segment_free_xz` of the XZ coordinates)."""
        a = np.asarray(a, float)
        b = np.asarray(b, float)
        return self.segment_free_xz(float(a[0]), float(a[2]), float(b[0]), float(b[2]), step)

    def segment_free_xz(self, ax: float, az: float, bx: float, bz: float, step: float | None = None) -> bool:
        """:meth:`segment_free` of plain floats. Short segments (every agent step and collision
        bisection) are tested point by point with the same arithmetic as the array path
        (``np.linspace`` then ``walkable_points``), stopping at the first blocked point."""
        dx, dz = bx - ax, bz - az
        n = max(2, math.ceil(math.hypot(dx, dz) / (step or self.cell_m / 2)) + 1)
        if n <= SCALAR_SEGMENT_POINTS:  # (non-finite ends raised above, as they always did)
            return self._segment_free_scalar(ax, az, dx, dz, n)
        t = np.linspace(0.0, 1.0, n)
        pts = np.stack([ax + t * dx, az + t * dz], axis=1)
        return bool(self.walkable_points(pts).all())

    def _segment_free_scalar(self, ax: float, az: float, dx: float, dz: float, n: int) -> bool:
        """``n`` points of ``a → a + d`` in Python floats (bit-identical to ``np.linspace``:
        ``t_i = i * (1 / (n - 1))``, ``t_{n-1} = 1``)."""
        ox, oz = self.origin_xz
        cell = self.cell_m
        rows, cols = self.walkable.shape
        walk = self.walkable
        step = 1.0 / (n - 1)
        last = n - 1
        for i in range(n):
            t = 1.0 if i == last else i * step
            r = math.floor((az + t * dz - oz) / cell)
            c = math.floor((ax + t * dx - ox) / cell)
            if not (0 <= r < rows and 0 <= c < cols and walk[r, c]):
                return False
        return True

    def segments_free(self, a, bs: np.ndarray) -> np.ndarray:
        """(m,) bool: whether each straight segment ``a → bs[i]`` stays on walkable cells."""
        a = np.asarray(a, float)
        bs = np.atleast_2d(np.asarray(bs, float))
        dx, dz = bs[:, 0] - a[0], bs[:, 2] - a[2]
        k = max(2, math.ceil(float(np.hypot(dx, dz).max(initial=0.0)) / (self.cell_m / 2)) + 1)
        t = np.linspace(0.0, 1.0, k)
        x = a[0] + dx[:, None] * t[None, :]
        z = a[2] + dz[:, None] * t[None, :]
        ok = self.walkable_points(np.stack([x.ravel(), z.ravel()], axis=1)).reshape(len(bs), k)
        return ok.all(axis=1)

    def _descent(self, fld: np.ndarray) -> np.ndarray:
        """Per cell, the flat index of its 8-neighbour with the smallest field value (-1: none lower)."""
        cache = self.__dict__.setdefault("_descents", {})
        hit = cache.get(id(fld))
        if hit is not None and hit[0] is fld:
            return hit[1]
        rows, cols = self.shape
        pad = np.pad(fld, 1, constant_values=np.inf)
        offs = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]
        stack = np.stack([pad[1 + dr:1 + dr + rows, 1 + dc:1 + dc + cols] for dr, dc in offs])
        k = np.argmin(stack, axis=0)
        best = np.take_along_axis(stack, k[None], axis=0)[0]
        rr, cc = np.indices((rows, cols))
        d = np.array(offs)
        nxt = (rr + d[k, 0]) * cols + (cc + d[k, 1])
        nxt[~(best < fld)] = -1
        if len(cache) > FIELD_CACHE:
            cache.clear()
        cache[id(fld)] = (fld, nxt)
        return nxt

    def path(self, a, b) -> list[np.ndarray]:
        """Waypoints a → b (inclusive, on the floor); [] when unreachable.

        Steepest descent over the geodesic field from ``a``'s cell to the goal, then string
        pulling: from each kept waypoint jump to the farthest later point in straight sight."""
        sa = self.snap(a)
        fld = self.geodesic_field(b)
        if sa is None or fld is None or not np.isfinite(fld[sa[0]]):
            return []
        sb = self.snap(b)
        goal = np.array([b[0], self.floor_at(b), b[2]]) if sb and sb[1] == 0 else self.cell_center(*sb[0])
        start = np.array([a[0], self.floor_at(a), a[2]]) if sa[1] == 0 else self.cell_center(*sa[0])
        base = self._fields.get(self._field_key(b), fld)
        nxt = self._descent(base).ravel()
        cols = self.shape[1]
        k = sa[0][0] * cols + sa[0][1]
        cells = []
        for _ in range(self.walkable.size):
            k = int(nxt[k])
            if k < 0:
                break
            cells.append(divmod(k, cols))
        pts = [start] + [self.cell_center(r, c) for r, c in cells]
        # the descent may stop at the first point from which the goal is in straight sight
        seen = np.nonzero(self.segments_free(goal, np.asarray(pts)))[0]
        if len(seen):
            pts = pts[:int(seen[0]) + 1]
        return self._pull([*pts, goal])

    def _pull(self, pts: list[np.ndarray]) -> list[np.ndarray]:
        """String pulling: from each kept waypoint, jump to the last of the following points that are all
        in straight sight (one batched visibility test per kept waypoint)."""
        arr = np.asarray(pts, dtype=np.float64)
        out = [pts[0]]
        i = 0
        while i < len(pts) - 1:
            free = self.segments_free(arr[i], arr[i + 1:])
            blocked = np.nonzero(~free)[0]
            # the last point of the first run in straight sight (at least the next one)
            j = i + max(1, int(blocked[0]) if len(blocked) else len(free))
            out.append(pts[j])
            i = j
        return out

    # ------------------------------------------------------------------ sampling and maps
    def sample(self, rng: np.random.Generator, component: int | None = None) -> np.ndarray:
        comp = self.largest_component() if component is None else component
        cells = np.flatnonzero(self.labels.ravel() == comp) if comp else np.flatnonzero(self.walkable.ravel())
        if len(cells) == 0:
            raise ValueError("no walkable cell")
        k = int(cells[int(rng.integers(len(cells)))])
        r, c = divmod(k, self.shape[1])
        jx, jz = rng.uniform(-0.45, 0.45, size=2) * self.cell_m
        p = self.cell_center(r, c)
        return np.array([p[0] + jx, p[1], p[2] + jz])

    def topdown(self) -> TopDownMap:
        return TopDownMap(mask=self.walkable.copy(), origin_xz=self.origin_xz, cell_m=self.cell_m,
                          floor_y=self.floor_y,
                          extra={"blocked": self.blocked.copy(), "has_floor": np.isfinite(self.floor_h),
                                 "components": self.labels.copy()})

    def stats(self) -> dict:
        return {"shape": list(self.shape), "cell_m": self.cell_m, "floor_y": self.floor_y,
                "walkable_cells": int(self.walkable.sum()),
                "walkable_area_m2": float(self.walkable.sum() * self.cell_m ** 2),
                "components": int(self.n_components), "build_s": round(self.build_s, 4)}

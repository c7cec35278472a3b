"""The embedded simulator ``mesh``: trimesh scenes, Embree rendering, grid navigation.

Agent positions are on the floor; the camera sits ``camera_height_m`` above. ``forward`` moves
``forward_step_m`` and is checked against the walkability grid (which already keeps the agent
radius from obstacles); a blocked move stops at the wall and, with ``allow_sliding``, slides
along it by the unblocked tangential part of the step (``collided=True`` whenever the move was
blocked or shortened). ``left`` / ``right`` turn exactly ``turn_angle_deg``.

Rendering: heading-centred ERPs (``erp.py``), range depth float32 with ``inf`` where no surface
was hit (RGB black there); perspective views use the same ray caster, depth also range.
Navigation works per floor level: the grid for a point's level is built on first use (a scene's
default level is its lowest large upward-facing surface); points on another level, off the grid
or unreachable give ``inf`` geodesics — never an exception. Scenes (mesh, grids, geodesic fields)
are cached, so reloading a scene is free.
"""

from __future__ import annotations

import logging
import math
import os
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..actions import FORWARD, LEFT, RIGHT, STOP
from ..errors import DataError, SimulatorError
from .base import AgentState, Observation, StepResult, TopDownMap, finite_point, resolve_scene_path
from .navgrid import GridSpec, NavGrid
from .render import RayCaster, Renderer
from .scene import SceneMesh, load_scene_mesh

log = logging.getLogger(__name__)
INF = float("inf")


def default_floor_y(mesh: SceneMesh) -> float:
    """Height of the lowest large upward-facing surface (area-weighted 10 cm histogram)."""
    tri = mesh.triangles.astype(np.float64)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(n, axis=1)
    up = (area > 0) & (n[:, 1] > 0.9 * np.maximum(2 * area, 1e-12))
    if not up.any():
        return float(mesh.bounds[0][1])
    y = tri[up, :, 1].mean(axis=1)
    bins = np.floor(y / 0.1).astype(np.int64)
    lo = bins.min()
    hist = np.bincount(bins - lo, weights=area[up])
    b = int(np.nonzero(hist >= 0.25 * hist.max())[0][0])
    sel = (bins - lo) == b
    return float(np.average(y[sel], weights=area[up][sel]))


class _LoadedScene:
    def __init__(self, path: str, mesh: SceneMesh, threads: int | None):
        self.path = path
        self.mesh = mesh
        self.caster = RayCaster(mesh.vertices, mesh.faces, threads=threads)
        self.renderer = Renderer(mesh, self.caster)
        self.grids: list[NavGrid] = []
        self.default_floor = default_floor_y(mesh)

    def close(self) -> None:
        self.caster.close()


class MeshSimulator:
    """Embedded backend implementing :class:`~panovln_cli.sim.base.Simulator`."""

    name = "mesh"

    def __init__(self, sim_cfg: Any = None, scenes_dir: str | None = None, **_: Any):
        if sim_cfg is None:
            from ..config.sections.sim import SimConfig

            sim_cfg = SimConfig()
        self.cfg = sim_cfg
        self.scenes_dir = scenes_dir if scenes_dir is not None else sim_cfg.scenes_dir
        self.spec = GridSpec(cell_m=sim_cfg.grid_cell_m, agent_radius_m=sim_cfg.agent_radius_m,
                             agent_height_m=sim_cfg.agent_height_m,
                             max_step_height_m=sim_cfg.max_step_height_m, snap_m=sim_cfg.nav_snap_m,
                             level_tolerance_m=sim_cfg.nav_level_tolerance_m,
                             inside_test=sim_cfg.nav_inside_test)
        self._cache: OrderedDict[str, _LoadedScene] = OrderedDict()
        self._scene: _LoadedScene | None = None
        self._scene_id: str | None = None
        self._pos: np.ndarray | None = None
        self._heading = 0.0

    # ------------------------------------------------------------------ scenes
    def resolve_scene(self, scene_id: str) -> str:
        return resolve_scene_path(scene_id, self.scenes_dir)

    def load_scene(self, scene_id: str) -> None:
        path = self.resolve_scene(str(scene_id))
        key = os.path.abspath(path)
        if key in self._cache:
            self._cache.move_to_end(key)
        else:
            if not os.path.isfile(path):
                raise DataError(f"scene '{scene_id}' not found", where=path,
                                fix="check --scenes-dir (bench.scenes_dir for R2R-CE/RxR-CE, else sim.scenes_dir) "
                                    "and the episode's scene_id")
            self._cache[key] = _LoadedScene(key, load_scene_mesh(path, up_axis=self.cfg.scene_up_axis),
                                            self.cfg.threads)
            while len(self._cache) > self.cfg.scene_cache:
                _, old = self._cache.popitem(last=False)
                if old is not self._scene:
                    old.close()
        self._scene = self._cache[key]
        self._scene_id = str(scene_id)
        self._pos = None

    def load_mesh(self, mesh: SceneMesh, scene_id: str = "<memory>") -> None:
        """Use an in-memory :class:`SceneMesh` (tests, procedural scenes not yet written)."""
        self._scene = _LoadedScene(scene_id, mesh, self.cfg.threads)
        self._cache[scene_id] = self._scene
        self._scene_id = scene_id
        self._pos = None

    @property
    def scene_id(self) -> str | None:
        return self._scene_id

    def _need(self) -> _LoadedScene:
        if self._scene is None:
            raise SimulatorError("no scene loaded", fix="call load_scene(scene_id) first")
        return self._scene

    def mesh_stats(self) -> dict:
        s = self._need()
        out = s.mesh.stats()
        out["default_floor_y"] = s.default_floor
        out["grids"] = [g.stats() for g in s.grids]
        return out

    def grid_for(self, y: float | None = None) -> NavGrid:
        """The walkability grid of the floor level containing height ``y`` (built on first use)."""
        s = self._need()
        y = s.default_floor if y is None else float(y)
        tol = self.spec.level_tolerance_m
        near = [g for g in s.grids if abs(g.floor_y - y) <= tol]
        if near:
            return min(near, key=lambda g: abs(g.floor_y - y))
        floor = s.default_floor if abs(y - s.default_floor) <= tol else y
        g = NavGrid.build(s.caster, s.mesh.bounds, floor, self.spec)
        log.debug("built nav grid for %s at y=%.2f: %s", s.path, floor, g.stats())
        s.grids.append(g)
        return g

    @property
    def navgrid(self) -> NavGrid:
        return self.grid_for(None if self._pos is None else float(self._pos[1]))

    # ------------------------------------------------------------------ agent
    def reset(self, position: Sequence[float], rotation: Sequence[float]) -> AgentState:
        self._need()
        self.set_state(AgentState(np.asarray(position, np.float64), np.asarray(rotation, np.float64)))
        return self.get_state()

    def get_state(self) -> AgentState:
        if self._pos is None:
            raise SimulatorError("the agent has not been placed", fix="call reset(position, rotation) first")
        return AgentState.from_heading(self._pos.copy(), self._heading)

    def set_state(self, state: AgentState) -> None:
        p = np.asarray(state.position, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(p)):
            raise SimulatorError(f"invalid agent position {p.tolist()}", fix="pass a finite [x, y, z]")
        self._pos = p.copy()
        self._heading = float(state.heading)

    def step(self, action: int) -> StepResult:
        self._need()
        state = self.get_state()
        a = int(action)
        if a == STOP:
            return StepResult(state, collided=False, stopped=True)
        if a in (LEFT, RIGHT):
            turn = math.radians(self.cfg.turn_angle_deg) * (1.0 if a == LEFT else -1.0)
            self._heading = math.remainder(self._heading + turn, 2 * math.pi)
            return StepResult(self.get_state())
        if a != FORWARD:
            raise SimulatorError(f"unknown action id {action}", fix="use 0 stop, 1 forward, 2 left, 3 right")
        new, collided = self.try_move(self._pos, self._heading)
        self._pos = new
        return StepResult(self.get_state(), collided=collided)

    def try_move(self, pos: np.ndarray, heading: float, distance: float | None = None) -> tuple[np.ndarray, bool]:
        """Where a forward step from ``pos`` ends (collision + sliding) and whether it was blocked."""
        g = self.grid_for(float(pos[1]))
        dist = self.cfg.forward_step_m if distance is None else distance
        d = np.array([-math.sin(heading), 0.0, -math.cos(heading)]) * dist
        target = pos + d
        if g.segment_free(pos, target):
            return self._on_floor(g, target), False
        if not g.walkable_points(pos[None])[0]:
            # the agent stands off the walkable area (a start pose from another backend's navmesh):
            # let it step onto the walkable area rather than trapping it
            if g.walkable_points(target[None])[0]:
                return self._on_floor(g, target), False
            s = g.snap(pos, max_m=dist)
            if s is not None and s[1] > 0:
                return self._on_floor(g, g.cell_center(*s[0])), True
            return pos.copy(), True
        t = self._free_fraction(g, pos, d)
        p1 = pos + t * d
        if self.cfg.allow_sliding:
            rest = (1.0 - t) * d
            best, gain = p1, 0.0
            for slide in self._slide_directions(g, pos + min(1.0, t + 0.05) * d, rest):
                t2 = self._free_fraction(g, p1, slide)
                if t2 * np.linalg.norm(slide) > gain + 1e-6:
                    best, gain = p1 + t2 * slide, t2 * float(np.linalg.norm(slide))
            p1 = best
        return self._on_floor(g, p1), True

    @staticmethod
    def _free_fraction(g: NavGrid, p: np.ndarray, d: np.ndarray, iters: int = 12) -> float:
        """Largest ``t`` (bisection) with ``p → p + t·d`` free; the ends in plain floats (the same
        arithmetic as ``p + mid * d`` on arrays)."""
        px, pz, dx, dz = float(p[0]), float(p[2]), float(d[0]), float(d[2])
        lo, hi = 0.0, 1.0
        for _ in range(iters):
            mid = 0.5 * (lo + hi)
            if g.segment_free_xz(px, pz, px + mid * dx, pz + mid * dz):
                lo = mid
            else:
                hi = mid
        return lo

    @staticmethod
    def _slide_directions(g: NavGrid, p: np.ndarray, rest: np.ndarray) -> list[np.ndarray]:
        """Candidate slides for the blocked remainder ``rest``: its part tangent to the wall
        (normal from the smoothed clearance gradient) and its two axis components (grid walls)."""
        out = []
        n = MeshSimulator._wall_normal(g, p)
        if n is not None:
            into = float(rest @ n)
            if into < 0:
                out.append(rest - into * n)
        for axis in (0, 2):
            comp = np.zeros(3)
            comp[axis] = rest[axis]
            out.append(comp)
        return [v for v in out if np.linalg.norm(v) > 1e-6]

    @staticmethod
    def _wall_normal(g: NavGrid, p: np.ndarray) -> np.ndarray | None:
        """Unit XZ normal pointing from the obstacle into the walkable area near ``p``."""
        rc = g.cell_index(p)
        if rc is None:
            return None
        gr, gc = g.clearance_gradient()
        n = np.array([gc[rc], 0.0, gr[rc]], dtype=np.float64)  # col ~ +X, row ~ +Z
        norm = np.linalg.norm(n)
        return n / norm if norm > 1e-9 else None

    @staticmethod
    def _on_floor(g: NavGrid, p: np.ndarray) -> np.ndarray:
        q = np.array(p, dtype=np.float64)
        rc = g.cell_index(q)
        if rc is not None and np.isfinite(g.floor_h[rc]):
            q[1] = float(g.floor_h[rc])
        return q

    # ------------------------------------------------------------------ rendering
    def _pose(self, state: AgentState | None) -> tuple[np.ndarray, float]:
        if state is not None:
            return np.asarray(state.position, np.float64), float(state.heading)
        st = self.get_state()
        return st.position, self._heading

    def render_erp(self, height: int | None = None, *, depth: bool | None = None,
                   state: AgentState | None = None) -> Observation:
        pos, heading = self._pose(state)
        return self.render_erp_at(pos, heading, height, depth=depth)

    def render_erp_at(self, position: Sequence[float], heading: float, height: int | None = None, *,
                      depth: bool | None = None, camera_height: float | None = None) -> Observation:
        s = self._need()
        h = int(height or self.cfg.erp_height)
        cam = np.asarray(position, np.float64) + [0.0, self.cfg.camera_height_m if camera_height is None
                                                  else camera_height, 0.0]
        rgb, dep = s.renderer.render_erp(cam, heading, h, depth=self.cfg.depth if depth is None else depth,
                                         sampling=self.cfg.erp_sampling)
        return Observation(rgb=rgb, depth=dep, kind="erp")

    def render_perspective(self, hfov_deg: float | None = None, width: int | None = None,
                           height: int | None = None, *, depth: bool | None = None,
                           state: AgentState | None = None) -> Observation:
        s = self._need()
        pos, heading = self._pose(state)
        hfov = float(hfov_deg or self.cfg.perspective_hfov_deg)
        cam = pos + [0.0, self.cfg.camera_height_m, 0.0]
        rgb, dep = s.renderer.render_perspective(
            cam, heading, hfov, int(width or self.cfg.perspective_width),
            int(height or self.cfg.perspective_height), depth=self.cfg.depth if depth is None else depth)
        return Observation(rgb=rgb, depth=dep, kind="perspective", hfov_deg=hfov)

    def raycast(self, origins, directions, max_dist=None) -> tuple[np.ndarray, np.ndarray]:
        """World rays (N,3) -> (distance (N,) float32, inf on miss, in |direction| units; face id, -1)."""
        t, prim, _, _ = self._need().caster.cast(origins, directions, max_dist)
        return t, prim

    # ------------------------------------------------------------------ navigation
    def geodesic_distance(self, a, b) -> float:
        try:
            pa = finite_point(a)
            goals = np.asarray(b, dtype=np.float64)
            goals = goals[None] if goals.ndim == 1 else goals
            if pa is None or goals.ndim != 2 or goals.shape[1] != 3:
                return INF
            goals = goals[np.all(np.isfinite(goals), axis=1)]
            if not len(goals):
                return INF
            return float(self.grid_for(pa[1]).distance(pa, goals))
        except (ValueError, TypeError, IndexError) as e:
            log.warning("geodesic_distance(%s, %s) failed: %s", a, b, e)
            return INF

    def is_navigable(self, p) -> bool:
        q = finite_point(p)
        return bool(q is not None and self.grid_for(q[1]).is_walkable(q))

    def sample_navigable_point(self, rng: np.random.Generator, component: int | None = None) -> np.ndarray:
        return self.navgrid.sample(rng, component)

    def shortest_path(self, a, b) -> list[np.ndarray]:
        pa, pb = finite_point(a), finite_point(b)
        if pa is None or pb is None:
            return []
        return self.grid_for(pa[1]).path(pa, pb)

    def topdown_map(self) -> TopDownMap:
        return self.navgrid.topdown()

    def close(self) -> None:
        for s in self._cache.values():
            s.close()
        self._cache.clear()
        self._scene = None

"""The ``habitat`` backend: the Simulator protocol over habitat-sim (≥ 0.2).

habitat-sim is imported lazily (it is installed with conda, not pip); when it is missing,
constructing :class:`HabitatSimulator` raises :class:`MissingDependencyError` with the install
line. The translation of our config into habitat objects lives in :mod:`.habitat_config` (pure
functions, unit tested against ``tests/fakes/habitat_sim``). Observations are converted to our
conventions: heading-centred ERP, RGB uint8, range depth float32 with ``inf`` where nothing was
hit. Sensors render at the configured resolutions (``sim.erp_height``, ``sim.perspective_*``);
other requested sizes are resized. Geodesics use the PathFinder (``ShortestPath`` /
``MultiGoalShortestPath``) and give ``inf`` when no path exists; discrete actions are habitat's
``move_forward`` / ``turn_left`` / ``turn_right`` with ``allow_sliding`` from the config.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..actions import STOP
from ..erp import resize
from ..errors import DataError, MissingDependencyError, SimulatorError
from . import habitat_config as hc
from .base import AgentState, Observation, StepResult, TopDownMap, finite_point, resolve_scene_path

log = logging.getLogger(__name__)
INF = float("inf")


def import_habitat_sim() -> Any:
    try:
        import habitat_sim
        import habitat_sim.utils.common
    except ImportError as e:
        raise MissingDependencyError("habitat-sim", install=hc.INSTALL,
                                     purpose="the 'habitat' simulator backend (sim.backend=habitat)") from e
    return habitat_sim


class HabitatSimulator:
    name = "habitat"

    def __init__(self, sim_cfg: Any = None, scenes_dir: str | None = None, seed: int = 0, **_: Any):
        if sim_cfg is None:
            from ..config.sections.sim import SimConfig

            sim_cfg = SimConfig(backend="habitat")
        self.hs = import_habitat_sim()
        self.cfg = sim_cfg
        self.scenes_dir = scenes_dir if scenes_dir is not None else sim_cfg.scenes_dir
        self.seed = int(seed)
        self._sim: Any = None
        self._scene_id: str | None = None
        self._scene_path: str | None = None
        self._placed = False

    # ------------------------------------------------------------------ scenes
    def resolve_scene(self, scene_id: str) -> str:
        return resolve_scene_path(scene_id, self.scenes_dir)

    def load_scene(self, scene_id: str) -> None:
        path = self.resolve_scene(str(scene_id))
        if path == self._scene_path and self._sim is not None:
            self._scene_id = str(scene_id)
            return
        if not self.cfg.habitat_scene_dataset_config and not os.path.isfile(path):
            raise DataError(f"scene '{scene_id}' not found", where=path,
                            fix="check sim.scenes_dir (habitat: data/scene_datasets) and the episode's scene_id")
        conf = hc.configuration(self.hs, self.cfg, path, self.seed)
        try:
            if self._sim is None:
                self._sim = self.hs.Simulator(conf)
            else:
                self._sim.reconfigure(conf)
        except Exception as e:  # habitat raises plain RuntimeErrors / asserts
            raise SimulatorError(f"habitat-sim could not load the scene: {e}", where=path,
                                 fix="check the scene file and sim.habitat_scene_dataset_config") from e
        pf = self._sim.pathfinder
        if self.cfg.habitat_navmesh_recompute or not getattr(pf, "is_loaded", True):
            ok = self._sim.recompute_navmesh(pf, hc.navmesh_settings(self.hs, self.cfg))
            if not ok:
                raise SimulatorError("habitat-sim could not build a navmesh", where=path,
                                     fix="provide the scene's .navmesh next to it")
        self._scene_path = path
        self._scene_id = str(scene_id)
        self._placed = False

    @property
    def scene_id(self) -> str | None:
        return self._scene_id

    def _need(self) -> Any:
        if self._sim is None:
            raise SimulatorError("no scene loaded", fix="call load_scene(scene_id) first")
        return self._sim

    @property
    def pathfinder(self) -> Any:
        return self._need().pathfinder

    # ------------------------------------------------------------------ agent
    def _agent(self) -> Any:
        return self._need().get_agent(0)

    def reset(self, position: Sequence[float], rotation: Sequence[float]) -> AgentState:
        self._need()
        self.set_state(AgentState(np.asarray(position, np.float64), np.asarray(rotation, np.float64)))
        return self.get_state()

    def get_state(self) -> AgentState:
        if not self._placed:
            raise SimulatorError("the agent has not been placed", fix="call reset(position, rotation) first")
        s = self._agent().get_state()
        return AgentState(np.asarray(s.position, dtype=np.float64).copy(), hc.from_habitat_rotation(s.rotation))

    def set_state(self, state: AgentState) -> None:
        p = np.asarray(state.position, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(p)):
            raise SimulatorError(f"invalid agent position {p.tolist()}", fix="pass a finite [x, y, z]")
        s = self.hs.agent.AgentState()
        s.position = p.astype(np.float32)
        s.rotation = hc.to_habitat_rotation(self.hs, state.rotation)
        try:
            self._agent().set_state(s, reset_sensors=True)
        except ValueError as e:  # habitat-sim's AgentState validators: non-finite / non-unit rotation
            raise SimulatorError(f"habitat-sim rejected the agent state: {e}", where="set_state",
                                 fix="pass a finite [x, y, z] position and a unit quaternion [x, y, z, w]") from e
        self._placed = True

    def step(self, action: int) -> StepResult:
        sim = self._need()
        a = int(action)
        if a == STOP:
            return StepResult(self.get_state(), stopped=True)
        name = hc.ACTION_NAMES.get(a)
        if name is None:
            raise SimulatorError(f"unknown action id {action}", fix="use 0 stop, 1 forward, 2 left, 3 right")
        if not self._placed:
            self.get_state()  # raises the clear error
        obs = sim.step(name)  # habitat-sim puts Agent.act's collision flag into the observations
        return StepResult(self.get_state(), collided=bool(obs.get("collided", False)))

    # ------------------------------------------------------------------ rendering
    def _observe(self, state: AgentState | None) -> dict:
        sim = self._need()
        if state is None:
            return sim.get_sensor_observations()
        saved = self.get_state() if self._placed else None
        self.set_state(state)
        try:
            return sim.get_sensor_observations()
        finally:
            if saved is not None:
                self.set_state(saved)

    def render_erp(self, height: int | None = None, *, depth: bool | None = None,
                   state: AgentState | None = None) -> Observation:
        obs = self._observe(state)
        fwd = self.cfg.habitat_erp_forward
        rgb = hc.erp_rgb(obs[hc.RGB_ERP], fwd)
        want_depth = self.cfg.depth if depth is None else depth
        dep = hc.erp_depth_to_range(obs[hc.DEPTH_ERP], fwd) if want_depth and hc.DEPTH_ERP in obs else None
        h = int(height or self.cfg.erp_height)
        if rgb.shape[0] != h:
            rgb = resize(rgb, 2 * h, h)
            dep = resize(dep, 2 * h, h) if dep is not None else None
        return Observation(rgb=rgb, depth=dep, kind="erp")

    def render_perspective(self, hfov_deg: float | None = None, width: int | None = None,
                           height: int | None = None, *, depth: bool | None = None,
                           state: AgentState | None = None) -> Observation:
        hfov = float(hfov_deg or self.cfg.perspective_hfov_deg)
        if abs(hfov - self.cfg.perspective_hfov_deg) > 1e-6:
            raise SimulatorError(f"the habitat pinhole sensor is configured with hfov "
                                 f"{self.cfg.perspective_hfov_deg}°, not {hfov}°",
                                 fix="set sim.perspective_hfov_deg to the field of view you need")
        obs = self._observe(state)
        rgb = np.ascontiguousarray(np.asarray(obs[hc.RGB_PIN])[..., :3], dtype=np.uint8)
        want_depth = self.cfg.depth if depth is None else depth
        dep = hc.pinhole_depth_to_range(obs[hc.DEPTH_PIN], hfov) if want_depth and hc.DEPTH_PIN in obs else None
        w, h = int(width or self.cfg.perspective_width), int(height or self.cfg.perspective_height)
        if (rgb.shape[1], rgb.shape[0]) != (w, h):
            rgb = resize(rgb, w, h)
            dep = resize(dep, w, h) if dep is not None else None
        return Observation(rgb=rgb, depth=dep, kind="perspective", hfov_deg=hfov)

    # ------------------------------------------------------------------ navigation
    def geodesic_distance(self, a, b) -> float:
        try:
            pa = finite_point(a)
            goals = np.asarray(b, dtype=np.float64)
            goals = goals[None] if goals.ndim == 1 else goals
            if pa is None or goals.ndim != 2 or goals.shape[1] != 3 or not np.all(np.isfinite(goals)):
                return INF
            if len(goals) == 1:
                path = self.hs.ShortestPath()
                path.requested_end = goals[0].astype(np.float32)
            else:
                path = self.hs.MultiGoalShortestPath()
                path.requested_ends = [g.astype(np.float32) for g in goals]
            path.requested_start = pa.astype(np.float32)
            if not self.pathfinder.find_path(path):
                return INF
            d = float(path.geodesic_distance)
            return d if math.isfinite(d) else INF
        except (ValueError, TypeError) as e:
            log.warning("geodesic_distance(%s, %s) failed: %s", a, b, e)
            return INF

    def is_navigable(self, p) -> bool:
        q = finite_point(p)
        return bool(q is not None and self.pathfinder.is_navigable(q.astype(np.float32)))

    def sample_navigable_point(self, rng: np.random.Generator) -> np.ndarray:
        pf = self.pathfinder
        pf.seed(int(rng.integers(0, 2**31 - 1)))
        return np.asarray(pf.get_random_navigable_point(), dtype=np.float64)

    def shortest_path(self, a, b) -> list[np.ndarray]:
        pa, pb = finite_point(a), finite_point(b)
        if pa is None or pb is None:
            return []
        path = self.hs.ShortestPath()
        path.requested_start = pa.astype(np.float32)
        path.requested_end = pb.astype(np.float32)
        if not self.pathfinder.find_path(path):
            return []
        return [np.asarray(p, dtype=np.float64) for p in path.points]

    def topdown_map(self) -> TopDownMap:
        pf = self.pathfinder
        lower, upper = (np.asarray(v, dtype=np.float64) for v in pf.get_bounds())
        y = float(self.get_state().position[1]) if self._placed else float(lower[1])
        cell = float(self.cfg.grid_cell_m)
        mask = np.asarray(pf.get_topdown_view(cell, y), dtype=bool)  # rows along Z, cols along X
        return TopDownMap(mask=mask, origin_xz=(float(lower[0]), float(lower[2])), cell_m=cell, floor_y=y,
                          extra={"bounds": [lower.tolist(), upper.tolist()]})

    def close(self) -> None:
        if self._sim is not None:
            try:
                self._sim.close()
            finally:
                self._sim = None
                self._scene_path = None

"""A fake ``habitat_sim`` for tests: the real package's class and attribute names (≥ 0.2), with a
tiny analytic world behind them, so our habitat backend runs without habitat-sim installed.

Mirrored names: SimulatorConfiguration, Configuration, Simulator (get_agent, step,
get_sensor_observations, pathfinder, recompute_navmesh, reconfigure, close), CameraSensorSpec, EquirectangularSensorSpec, SensorType, SensorSubType, NavMeshSettings,
PathFinder, ShortestPath, MultiGoalShortestPath; ``agent`` (AgentConfiguration, AgentState,
ActionSpec, ActuationSpec); ``utils.common`` (quat_from_coeffs, quat_to_coeffs); ``nav``.
Spec objects use ``__slots__`` so a misspelt attribute fails as it does on habitat's bindings.

Behaviour mirrored from habitat-sim's source (``simulator.py``, ``agent/agent.py``,
``utils/validators.py``): ``Simulator.step(action)`` returns the sensor observations plus
``"collided"`` (what ``Agent.act`` returned); there is no ``previous_step_collided`` attribute
(that is habitat-lab's wrapper). ``Agent.set_state`` runs the ``AgentState`` validators first and
raises ``ValueError`` for non-finite positions and non-unit quaternions (relative tolerance 1e-4).

The world: a navigable square ``[-HALF, HALF]²`` at y = 0 (convex, so geodesic = Euclidean),
a red marker at ``MARKER`` and, for depth, a sphere of radius ``DEPTH_RADIUS`` around the camera
(rendered as habitat does: cube-face planar depth for equirect, z-depth for pinhole).
``FORWARD_AT_EDGE = True`` emulates older builds whose equirect puts the heading at the seam.
"""

from __future__ import annotations

import math
from enum import Enum

import numpy as np

from . import agent, nav, utils  # noqa: F401
from .agent import AgentState
from .nav import MultiGoalShortestPath, NavMeshSettings, PathFinder, ShortestPath  # noqa: F401
from .utils.common import quat_to_coeffs

__version__ = "0.3.3-fake"
HALF = 5.0
MARKER = (0.0, 1.25, -3.0)
DEPTH_RADIUS = 4.0
FORWARD_AT_EDGE = False


class SensorType(Enum):
    NONE = 0
    COLOR = 1
    DEPTH = 2
    SEMANTIC = 4


class SensorSubType(Enum):
    NONE = 0
    PINHOLE = 1
    ORTHOGRAPHIC = 2
    FISHEYE = 3
    EQUIRECTANGULAR = 4


class _Spec:
    __slots__ = (
        "channels",
        "far",
        "gpu2gpu_transfer",
        "near",
        "noise_model",
        "orientation",
        "position",
        "resolution",
        "sensor_subtype",
        "sensor_type",
        "uuid",
    )

    def __init__(self) -> None:
        self.uuid = ""
        self.sensor_type = SensorType.COLOR
        self.sensor_subtype = SensorSubType.NONE
        self.resolution = [128, 128]
        self.position = [0.0, 1.5, 0.0]
        self.orientation = [0.0, 0.0, 0.0]
        self.channels = 4
        self.near = 0.01
        self.far = 1000.0
        self.noise_model = "None"
        self.gpu2gpu_transfer = False


class CameraSensorSpec(_Spec):
    __slots__ = ("hfov", "ortho_scale")

    def __init__(self) -> None:
        super().__init__()
        self.sensor_subtype = SensorSubType.PINHOLE
        self.hfov = 90.0
        self.ortho_scale = 0.1


class EquirectangularSensorSpec(_Spec):
    __slots__ = ()

    def __init__(self) -> None:
        super().__init__()
        self.sensor_subtype = SensorSubType.EQUIRECTANGULAR


class SimulatorConfiguration:
    __slots__ = (
        "allow_sliding",
        "create_renderer",
        "enable_physics",
        "frustum_culling",
        "gpu_device_id",
        "load_semantic_mesh",
        "navmesh_settings",
        "physics_config_file",
        "random_seed",
        "scene_dataset_config_file",
        "scene_id",
        "scene_light_setup",
    )

    def __init__(self) -> None:
        self.scene_id = ""
        self.scene_dataset_config_file = "default"
        self.gpu_device_id = 0
        self.allow_sliding = True
        self.enable_physics = False
        self.random_seed = 0
        self.create_renderer = True
        self.load_semantic_mesh = True
        self.frustum_culling = True
        self.physics_config_file = "data/default.physics_config.json"
        self.scene_light_setup = ""
        self.navmesh_settings = None


class Configuration:
    def __init__(self, sim_cfg: SimulatorConfiguration, agents: list) -> None:
        self.sim_cfg = sim_cfg
        self.agents = agents


class _Agent:
    def __init__(self, config) -> None:
        self.agent_config = config
        self.state = AgentState()

    def get_state(self) -> AgentState:
        s = AgentState()
        s.position = np.array(self.state.position, dtype=np.float32)
        s.rotation = self.state.rotation
        return s

    def set_state(self, state: AgentState, reset_sensors: bool = True, infer_sensor_states: bool = True,
                  is_initial: bool = False) -> None:
        _validate_state(state)  # habitat-sim: attr.validate(state) -> all_is_finite, is_unit_length
        self.state = AgentState()
        self.state.position = np.array(state.position, dtype=np.float32)
        self.state.rotation = state.rotation


def _validate_state(state: AgentState) -> None:
    pos = np.asarray(state.position, dtype=np.float64)
    if not np.all(np.isfinite(pos)):
        raise ValueError(f"{pos} contains non-finite values which are forbidden in the position of {state}")
    q = state.rotation
    coeffs = quat_to_coeffs(q) if hasattr(q, "w") else np.asarray(q, dtype=np.float64)
    if not np.all(np.isfinite(coeffs)) or not np.isclose(np.linalg.norm(coeffs), 1.0, rtol=1e-4, atol=0):
        raise ValueError(f"{coeffs} is not a unit length vector which is required for rotation of {state}")


def _heading(q) -> float:
    x, y, z, w = quat_to_coeffs(q)
    fx = -(2.0 * (x * z + w * y))
    fz = -(1.0 - 2.0 * (x * x + y * y))
    return math.atan2(-fx, -fz)


class Simulator:
    def __init__(self, config: Configuration) -> None:
        self.closed = False
        self.pathfinder = PathFinder(HALF)
        self.recomputed_with = None
        self.reconfigure(config)

    def reconfigure(self, config: Configuration) -> None:
        if not isinstance(config, Configuration):
            raise TypeError("expected habitat_sim.Configuration")
        self.config = config
        self._agents = [_Agent(a) for a in config.agents]

    def get_agent(self, agent_id: int) -> _Agent:
        return self._agents[agent_id]

    def recompute_navmesh(self, pathfinder, settings) -> bool:
        self.recomputed_with = settings
        return True

    def step(self, action: str) -> dict:
        ag = self._agents[0]
        spec = ag.agent_config.action_space[action]
        h = _heading(ag.state.rotation)
        if spec.name == "move_forward":
            p = np.array(ag.state.position, dtype=np.float64)
            target = p + spec.actuation.amount * np.array([-math.sin(h), 0.0, -math.cos(h)])
            inside = np.all(np.abs(target[[0, 2]]) <= HALF)
            if inside:
                new = target
            elif self.config.sim_cfg.allow_sliding:
                new = target.copy()
                new[[0, 2]] = np.clip(target[[0, 2]], -HALF, HALF)
            else:
                new = p
            collided = not inside
            ag.state.position = new.astype(np.float32)
        elif spec.name in ("turn_left", "turn_right"):
            from .utils.common import quat_from_coeffs

            sign = 1.0 if spec.name == "turn_left" else -1.0
            h2 = h + sign * math.radians(spec.actuation.amount)
            ag.state.rotation = quat_from_coeffs([0.0, math.sin(h2 / 2), 0.0, math.cos(h2 / 2)])
            collided = False
        else:
            raise KeyError(action)
        obs = self.get_sensor_observations()
        obs["collided"] = collided  # habitat-sim: agent_observation["collided"] = collided_dict[agent_id]
        return obs

    def get_sensor_observations(self, agent_ids=0) -> dict:
        ag = self._agents[0]
        h = _heading(ag.state.rotation)
        out = {}
        for spec in ag.agent_config.sensor_specifications:
            rows, cols = spec.resolution
            cam = np.array(ag.state.position, dtype=np.float64) + np.asarray(spec.position)
            if spec.sensor_subtype == SensorSubType.EQUIRECTANGULAR:
                d = _equirect_dirs(rows, cols)
                plane = np.abs(d).max(axis=-1)
            else:
                d = _pinhole_dirs(spec.hfov, rows, cols)
                plane = np.abs(d[..., 2])
            if spec.sensor_type == SensorType.DEPTH:
                out[spec.uuid] = (DEPTH_RADIUS * plane).astype(np.float32)
            else:
                world = d @ np.array([[math.cos(h), 0, math.sin(h)], [0, 1, 0], [-math.sin(h), 0, math.cos(h)]]).T
                to = np.asarray(MARKER) - cam
                to /= np.linalg.norm(to)
                img = np.full((rows, cols, 4), 128, np.uint8)
                img[world @ to > math.cos(math.radians(8))] = (255, 0, 0, 255)
                out[spec.uuid] = img
        return out

    def close(self) -> None:
        self.closed = True


def _equirect_dirs(rows: int, cols: int) -> np.ndarray:
    """Camera-frame unit ray of every pixel of habitat's equirect output (row 0 up)."""
    phi = (np.arange(cols) + 0.5) * 2 * math.pi / cols
    theta = math.pi - (np.arange(rows) + 0.5) * math.pi / rows  # image row 0 is the top (GL y = H)
    p, t = np.meshgrid(phi, theta)
    d = np.stack([-np.sin(p) * np.sin(t), -np.cos(t), np.cos(p) * np.sin(t)], axis=-1)
    if FORWARD_AT_EDGE:
        d = d * np.array([-1.0, 1.0, -1.0])
    return d


def _pinhole_dirs(hfov: float, rows: int, cols: int) -> np.ndarray:
    f = (cols / 2) / math.tan(math.radians(float(hfov)) / 2)
    x, y = np.meshgrid((np.arange(cols) + 0.5 - cols / 2) / f, (rows / 2 - (np.arange(rows) + 0.5)) / f)
    d = np.stack([x, y, -np.ones_like(x)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)

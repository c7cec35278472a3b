"""Pure translation from our :class:`SimConfig` to habitat-sim objects, and image conventions.

Every function takes the ``habitat_sim`` module as its first argument (the real one, or the
fake in ``tests/fakes`` that mirrors its class and attribute names), so the translation is unit
tested without habitat-sim installed.

Image conventions (read from habitat-sim's ``src/shaders/equirectangular.frag`` and
``EquirectangularSensor.cpp``):

* the equirectangular shader maps ``phi = 2π·x/W`` to the cube-map direction
  ``(-sin φ sin θ, -cos θ, cos φ sin θ)`` in current releases: column W/2 looks along the
  camera's -Z (forward) and W/4 to its left — the same heading-centred layout as ours
  (``erp.py``). Releases before that shader change used the opposite signs (forward at the
  seam); ``sim.habitat_erp_forward = "edge"`` rolls such ERPs by W/2.
* depth from cube-map sensors is unprojected per cube face, i.e. planar depth along the axis of
  the face a ray falls on: range = depth / max(|dx|, |dy|, |dz|) for the unit ray d. Pinhole
  depth is planar along -Z: range = depth / |dz|. Zero (no hit) becomes ``inf`` like the mesh
  backend.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..erp import erp_ray_directions, perspective_ray_directions

RGB_ERP, DEPTH_ERP = "panovln_erp_rgb", "panovln_erp_depth"
RGB_PIN, DEPTH_PIN = "panovln_pinhole_rgb", "panovln_pinhole_depth"
ACTION_NAMES = {1: "move_forward", 2: "turn_left", 3: "turn_right"}  # VLN-CE ids -> habitat names
INSTALL = "conda install habitat-sim headless -c conda-forge -c aihabitat"


def _spec(hs: Any, cls_name: str, uuid: str, sensor_type: Any, resolution: list[int], height: float,
          subtype: Any) -> Any:
    s = getattr(hs, cls_name)()
    s.uuid = uuid
    s.sensor_type = sensor_type
    s.resolution = resolution
    s.position = [0.0, float(height), 0.0]
    s.orientation = [0.0, 0.0, 0.0]
    s.sensor_subtype = subtype
    if sensor_type == hs.SensorType.DEPTH:
        s.channels = 1
    return s


def sensor_specs(hs: Any, cfg: Any) -> list:
    """RGB (+ depth) equirectangular sensors at ``erp_height × 2·erp_height`` and pinhole sensors
    at ``perspective_*``, all at ``camera_height_m`` above the agent's base."""
    h = int(cfg.erp_height)
    erp_res = [h, 2 * h]
    pin_res = [int(cfg.perspective_height), int(cfg.perspective_width)]
    st, sub = hs.SensorType, hs.SensorSubType
    specs = [_spec(hs, "EquirectangularSensorSpec", RGB_ERP, st.COLOR, erp_res, cfg.camera_height_m,
                   sub.EQUIRECTANGULAR),
             _spec(hs, "CameraSensorSpec", RGB_PIN, st.COLOR, pin_res, cfg.camera_height_m, sub.PINHOLE)]
    specs[1].hfov = float(cfg.perspective_hfov_deg)
    if cfg.depth:
        specs.append(_spec(hs, "EquirectangularSensorSpec", DEPTH_ERP, st.DEPTH, erp_res, cfg.camera_height_m,
                           sub.EQUIRECTANGULAR))
        pin = _spec(hs, "CameraSensorSpec", DEPTH_PIN, st.DEPTH, pin_res, cfg.camera_height_m, sub.PINHOLE)
        pin.hfov = float(cfg.perspective_hfov_deg)
        specs.append(pin)
    return specs


def action_space(hs: Any, cfg: Any) -> dict:
    spec, act = hs.agent.ActionSpec, hs.agent.ActuationSpec
    return {"move_forward": spec("move_forward", act(amount=float(cfg.forward_step_m))),
            "turn_left": spec("turn_left", act(amount=float(cfg.turn_angle_deg))),
            "turn_right": spec("turn_right", act(amount=float(cfg.turn_angle_deg)))}


def agent_configuration(hs: Any, cfg: Any) -> Any:
    a = hs.agent.AgentConfiguration()
    a.height = float(cfg.agent_height_m)
    a.radius = float(cfg.agent_radius_m)
    a.sensor_specifications = sensor_specs(hs, cfg)
    a.action_space = action_space(hs, cfg)
    return a


def navmesh_settings(hs: Any, cfg: Any) -> Any:
    n = hs.NavMeshSettings()
    n.set_defaults()
    n.agent_radius = float(cfg.agent_radius_m)
    n.agent_height = float(cfg.agent_height_m)
    n.agent_max_climb = float(cfg.max_step_height_m)
    return n


def simulator_configuration(hs: Any, cfg: Any, scene_path: str, seed: int = 0) -> Any:
    s = hs.SimulatorConfiguration()
    s.scene_id = scene_path
    if cfg.habitat_scene_dataset_config:
        s.scene_dataset_config_file = cfg.habitat_scene_dataset_config
    s.gpu_device_id = int(cfg.gpu_device_id)
    s.allow_sliding = bool(cfg.allow_sliding)
    s.enable_physics = False
    s.random_seed = int(seed)
    return s


def configuration(hs: Any, cfg: Any, scene_path: str, seed: int = 0) -> Any:
    """The ``habitat_sim.Configuration`` for one scene and our single agent."""
    return hs.Configuration(simulator_configuration(hs, cfg, scene_path, seed), [agent_configuration(hs, cfg)])


# ---------------------------------------------------------------------- quaternions
def to_habitat_rotation(hs: Any, xyzw) -> Any:
    """``[x, y, z, w]`` -> habitat's quaternion (numpy-quaternion) via its own helper."""
    return hs.utils.common.quat_from_coeffs(np.asarray(xyzw, dtype=np.float64))


def from_habitat_rotation(q: Any) -> np.ndarray:
    """habitat quaternion (numpy-quaternion / magnum / [x,y,z,w] array) -> ``[x, y, z, w]``."""
    if all(hasattr(q, k) for k in ("x", "y", "z", "w")):
        return np.array([q.x, q.y, q.z, q.w], dtype=np.float64)
    if hasattr(q, "vector") and hasattr(q, "scalar"):  # magnum.Quaternion
        v = q.vector
        return np.array([v[0], v[1], v[2], q.scalar], dtype=np.float64)
    return np.asarray(q, dtype=np.float64).reshape(4)


# ---------------------------------------------------------------------- images
def erp_rgb(obs: np.ndarray, forward: str = "center") -> np.ndarray:
    """habitat equirect RGBA (H, W, 4) -> our heading-centred RGB uint8."""
    rgb = np.ascontiguousarray(np.asarray(obs)[..., :3], dtype=np.uint8)
    return np.roll(rgb, rgb.shape[1] // 2, axis=1) if forward == "edge" else rgb


def erp_depth_to_range(depth: np.ndarray, forward: str = "center") -> np.ndarray:
    """habitat equirect depth (cube-face planar) -> our range depth float32 (inf where 0)."""
    d = np.asarray(depth, dtype=np.float32)
    if d.ndim == 3:
        d = d[..., 0]
    if forward == "edge":
        d = np.roll(d, d.shape[1] // 2, axis=1)
    rays = erp_ray_directions(d.shape[1], d.shape[0])
    out = d / np.abs(rays).max(axis=-1)
    return np.where(d > 0, out, np.float32(np.inf)).astype(np.float32)


def pinhole_depth_to_range(depth: np.ndarray, hfov_deg: float) -> np.ndarray:
    d = np.asarray(depth, dtype=np.float32)
    if d.ndim == 3:
        d = d[..., 0]
    rays = perspective_ray_directions(float(hfov_deg), d.shape[1], d.shape[0])
    out = d / np.abs(rays[..., 2])
    return np.where(d > 0, out, np.float32(np.inf)).astype(np.float32)


def wrap_heading(h: float) -> float:
    return math.remainder(h, 2 * math.pi)

"""The Simulator protocol every backend implements, and the backend registry.

Frames and units follow DESIGN §3: Y up, forward -Z, positions in metres, rotations ``[x,y,z,w]``,
heading 0 along -Z and positive to the left. ERPs are heading-centred (``erp.py``); depth is range.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..erp import heading_to_quat, quat_to_heading
from ..registry import Registry


def finite_point(p: Any) -> np.ndarray | None:
    """``p`` as a float64 ``[x, y, z]``, or ``None`` if it is not 3 finite numbers (bad input to
    geodesic/navigability queries answers "unreachable", never raises)."""
    try:
        a = np.asarray(p, dtype=np.float64).reshape(3)
    except (ValueError, TypeError):
        return None
    return a if np.all(np.isfinite(a)) else None


@dataclass(frozen=True)
class AgentState:
    position: np.ndarray  # (3,) metres, on the floor (the agent's base)
    rotation: np.ndarray  # (4,) quaternion [x, y, z, w]
    # the exact heading a state was made from (from_heading): quaternion -> heading is not bit-exact,
    # so a simulator put back into a recorded state (batched evaluation) continues exactly as if it
    # had never left it
    heading_rad: float | None = field(default=None, compare=False, repr=False)

    @property
    def heading(self) -> float:
        return self.heading_rad if self.heading_rad is not None else quat_to_heading(self.rotation)

    @staticmethod
    def from_heading(position: Sequence[float], heading: float) -> AgentState:
        return AgentState(np.asarray(position, dtype=np.float64), heading_to_quat(heading), float(heading))


@dataclass(frozen=True)
class StepResult:
    state: AgentState
    collided: bool = False
    stopped: bool = False


@dataclass(frozen=True)
class Observation:
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray | None = None  # (H, W) float32 range in metres (inf where nothing was hit)
    kind: str = "erp"  # "erp" | "perspective"
    hfov_deg: float | None = None


@dataclass(frozen=True)
class TopDownMap:
    """Walkable area seen from above: ``mask[row, col]``; row grows with +Z, col with +X."""

    mask: np.ndarray  # (rows, cols) bool
    origin_xz: tuple[float, float]  # world (x, z) of the corner of cell (0, 0)
    cell_m: float
    floor_y: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    def to_pixel(self, points: Any) -> np.ndarray:
        """World points (N,3) -> (N,2) continuous (col, row) coordinates on ``mask``."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        col = (p[:, 0] - self.origin_xz[0]) / self.cell_m
        row = (p[:, 2] - self.origin_xz[1]) / self.cell_m
        return np.stack([col, row], axis=1)


@runtime_checkable
class Simulator(Protocol):
    """What every backend offers (mesh = embedded default, habitat = habitat-sim)."""

    name: str

    def load_scene(self, scene_id: str) -> None:
        """Load a scene (path relative to ``sim.scenes_dir``, or absolute)."""

    @property
    def scene_id(self) -> str | None: ...

    def reset(self, position: Sequence[float], rotation: Sequence[float]) -> AgentState:
        """Place the agent at an episode's start pose."""

    def step(self, action: int) -> StepResult:
        """stop=0, forward=1 (0.25 m, collision + sliding), left=2 / right=3 (15°)."""

    def get_state(self) -> AgentState: ...

    def set_state(self, state: AgentState) -> None: ...

    def render_erp(self, height: int | None = None, *, depth: bool = True,
                   state: AgentState | None = None) -> Observation:
        """Heading-centred ERP (W = 2H) at the camera height, for ``state`` or the current pose."""

    def render_perspective(self, hfov_deg: float = 90.0, width: int = 640, height: int = 480, *,
                           depth: bool = True, state: AgentState | None = None) -> Observation: ...

    def geodesic_distance(self, a: Sequence[float], b: Sequence[float] | Sequence[Sequence[float]]) -> float:
        """Shortest walkable distance from ``a`` to ``b`` (or to the nearest of several points);
        ``inf`` when unreachable — never an exception."""

    def is_navigable(self, p: Sequence[float]) -> bool: ...

    def sample_navigable_point(self, rng: np.random.Generator) -> np.ndarray: ...

    def shortest_path(self, a: Sequence[float], b: Sequence[float]) -> list[np.ndarray]:
        """Waypoints from ``a`` to ``b`` (inclusive); empty when unreachable."""

    def topdown_map(self) -> TopDownMap: ...

    def close(self) -> None: ...


def resolve_scene_path(scene_id: str, scenes_dir: str | None) -> str:
    """A scene id (relative to ``scenes_dir``, as in episode files) or an absolute/working-dir path."""
    import os

    if os.path.isabs(scene_id):
        return scene_id
    cand = os.path.join(scenes_dir, scene_id) if scenes_dir else scene_id
    if not os.path.exists(cand) and os.path.exists(scene_id):
        return os.path.abspath(scene_id)
    return cand


SimFactory = Callable[..., Simulator]
BACKENDS: Registry[Simulator] = Registry("simulator backend", "sim.backend", {
    # lazy: "module:attribute" strings are imported on first use
    "mesh": "panovln_cli.sim.mesh:MeshSimulator",
    "habitat": "panovln_cli.sim.habitat:HabitatSimulator",
})


def register_backend(name: str, factory: str | SimFactory) -> None:
    BACKENDS.register(name, factory)


def available_backends() -> list[str]:
    return BACKENDS.names()


def make_simulator(sim_cfg: Any, **kwargs: Any) -> Simulator:
    """Build the backend named by ``sim_cfg.backend`` (a ``SimConfig``)."""
    return BACKENDS.factory(sim_cfg.backend)(sim_cfg, **kwargs)


SYNTHETIC_HINT = "or evaluate on the embedded synthetic benchmark: panovln eval --bench synthetic --sim mesh"


def build_simulator(sim_cfg: Any, scenes_dir: str | None = None) -> Simulator:
    """:func:`make_simulator` for a command (eval, serve-robot): a backend whose package is missing is a
    :class:`MissingDependencyError` with how to install it and the embedded fallback."""
    from ..errors import MissingDependencyError

    kw = {"scenes_dir": scenes_dir} if scenes_dir is not None else {}
    try:
        return make_simulator(sim_cfg, **kw)
    except MissingDependencyError as exc:
        raise MissingDependencyError(exc.package, install=f"{exc.install}; {SYNTHETIC_HINT}",
                                     purpose=f"--sim {sim_cfg.backend}") from exc
    except ImportError as exc:
        from .habitat_config import INSTALL as HABITAT_INSTALL

        raise MissingDependencyError(
            "habitat-sim" if sim_cfg.backend == "habitat" else str(exc.name),
            install=f"{HABITAT_INSTALL} (habitat-sim has no Linux wheel on PyPI); {SYNTHETIC_HINT}",
            purpose=f"--sim {sim_cfg.backend}") from exc


class SimulatorPerScenesDir:
    """One open simulator at a time, rebuilt when the scenes directory changes (callers iterate over
    episodes grouped by their scenes directory); ``with`` closes the last one."""

    def __init__(self, sim_cfg: Any):
        self.sim_cfg = sim_cfg
        self.scenes_dir: str | None = None
        self.sim: Any = None

    def get(self, scenes_dir: str) -> Any:
        if self.sim is None or scenes_dir != self.scenes_dir:
            self.close()
            self.sim = make_simulator(self.sim_cfg, scenes_dir=scenes_dir)
            self.scenes_dir = scenes_dir
        return self.sim

    def close(self) -> None:
        if self.sim is not None:
            self.sim.close()
        self.sim, self.scenes_dir = None, None

    def __enter__(self) -> SimulatorPerScenesDir:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

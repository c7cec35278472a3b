"""Rerun recordings (``.rrd``) of a replayed episode or a live robot trial.

The optional ``rerun-sdk`` (``pip install "panovln[rerun]"``) is imported only here and only when
a recording is asked for; a missing one is a :class:`MissingDependencyError` naming the extra.

One recording has the sequence timeline ``step`` (number of executed actions; position index of
an eval record) and, for live trials, the duration timeline ``trial_time`` (seconds since the
trial started). Its entities, the same for an episode replay and a trial:

==========================  ================================================================
``instruction``             TextDocument (static)
``erp/rgb``                 the panorama: re-rendered at every position (replay), or the JPEG
                            sent with each policy request (trial)
``erp/depth``               DepthImage in metres, when the observation has depth
``map/walkable``            the top-down map of the scene (static; simulator scenes only)
``map/reference``           reference path (static, green)
``map/goal``                goal point and ``map/goal/success`` its success circle (static)
``map/path``                executed path up to the step (blue)
``map/agent``               agent position; ``map/agent/heading`` its heading arrow
``agent/action``            TextLog of each executed action
``agent/geodesic_to_goal``  Scalars (replay)
``plan/actions``            TextLog per policy call: planned actions, executed prefix E of H
``plan/uncertainty``        BarChart per call: one bar per planned action
``plan/uncertainty_mean``,
``plan/uncertainty_max``,
``plan/executed``,
``plan/latency_s``          Scalars per call
``trial/events``            TextLog (trial start and end)
==========================  ================================================================

Map coordinates: with a :class:`~panovln_cli.sim.base.TopDownMap` the 2D entities are in its
(col, row) cells, so they overlay ``map/walkable``; without one (a real robot's odometry) they
are metres in the ground plane.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..actions import ACTIONS
from ..errors import MissingDependencyError
from . import style

INSTALL_HINT = 'pip install "panovln[rerun]"'
APPLICATION_ID = "panovln"
STEP = "step"
TRIAL_TIME = "trial_time"
_GLYPH = {"forward": "F", "left": "L", "right": "R", "stop": "S"}
HEADING_ARROW_M = 0.6


def import_rerun(purpose: str = "--rerun recordings") -> Any:
    """The ``rerun`` module, or a :class:`MissingDependencyError` (exit 2) naming the extra."""
    try:
        import rerun as rr
    except ImportError as exc:
        raise MissingDependencyError("rerun-sdk", install=INSTALL_HINT, purpose=purpose) from exc
    return rr


# ----------------------------------------------------------------------------- planes
class MapPlane:
    """2D coordinates on a simulator's top-down map: (col, row) cells; heading 0 looks along −Z."""

    def __init__(self, tdmap: Any):
        self.tdmap = tdmap
        self.per_m = 1.0 / float(tdmap.cell_m)

    def to_2d(self, points: Any) -> np.ndarray:
        return self.tdmap.to_pixel(np.asarray(points, dtype=np.float64).reshape(-1, 3))

    def forward(self, heading: float) -> np.ndarray:
        return np.array([-math.sin(heading), -math.cos(heading)])


class GroundPlane:
    """Metres in the ground plane of odometry without a map: ``up="y"`` (simulator, habitat axes:
    plane (x, z), heading 0 along −Z) or ``up="z"`` (Go2 odometry: plane (x, y), yaw from +X)."""

    def __init__(self, up: str = "z"):
        if up not in ("y", "z"):
            raise ValueError(f"up must be 'y' or 'z', got {up!r}")
        self.up = up
        self.per_m = 1.0

    def to_2d(self, points: Any) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return p[:, [0, 2]] if self.up == "y" else p[:, [0, 1]]

    def forward(self, heading: float) -> np.ndarray:
        if self.up == "y":
            return np.array([-math.sin(heading), -math.cos(heading)])
        return np.array([math.cos(heading), math.sin(heading)])


def _circle(center: np.ndarray, radius: float, n: int = 64) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, n + 1)
    return np.stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)], axis=1)


def _depth_m(depth: np.ndarray) -> np.ndarray:
    """Float metres with no-hit (inf / nan) as 0, which Rerun shows as no depth."""
    d = np.asarray(depth, dtype=np.float32)
    return np.where(np.isfinite(d), d, 0.0).astype(np.float32)


# ----------------------------------------------------------------------------- recorder
class RerunRecorder:
    """Writes one ``.rrd`` file; safe to call from the trial's motion and request threads.

    ``live=True`` also stamps every entry with ``trial_time`` (seconds since the recorder was
    made). Use as a context manager, or call :meth:`close` (it flushes and finalises the file).
    """

    def __init__(self, path: str | Path, *, plane: MapPlane | GroundPlane | None = None,
                 name: str | None = None, live: bool = False, jpeg_quality: int = 90,
                 clock: Callable[[], float] = time.monotonic):
        rr = import_rerun()
        self.rr = rr
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.plane = plane
        self.live = live
        self.jpeg_quality = int(jpeg_quality)
        self._clock = clock
        self._t0 = clock()
        self._lock = threading.Lock()
        self._path2d: list[np.ndarray] = []
        self.steps: set[int] = set()
        self.calls = 0
        self.closed = False
        self.stream = rr.RecordingStream(APPLICATION_ID)  # its own stream: the global one is left alone
        if name:
            self.stream.send_recording_name(name)
        self.stream.save(str(self.path))

    # ------------------------------------------------------------------ plumbing
    def _log(self, entity: str, archetype: Any, *, step: int | None = None) -> None:
        with self._lock:
            if self.closed:
                return
            if step is None:
                self.stream.log(entity, archetype, static=True)
                return
            # time is per thread in Rerun: set it with every entry, under the lock
            self.stream.set_time(STEP, sequence=int(step))
            if self.live:
                self.stream.set_time(TRIAL_TIME, duration=max(0.0, self._clock() - self._t0))
            self.stream.log(entity, archetype)
            self.steps.add(int(step))

    def _plane(self) -> MapPlane | GroundPlane:
        if self.plane is None:
            self.plane = GroundPlane("y")
        return self.plane

    # ------------------------------------------------------------------ static scene
    def log_scene(self, *, tdmap: Any = None, reference: Any = None, goal: Any = None,
                  success_radius: float | None = None, instruction: str | None = None) -> None:
        """The static layer: instruction, walkable map, reference path, goal and success circle."""
        rr = self.rr
        if instruction:
            self._log("instruction", rr.TextDocument(instruction))
        if tdmap is not None:
            from .topdown import mask_rgb

            if self.plane is None:
                self.plane = MapPlane(tdmap)
            # Rerun draws image pixel (c, r) over [c, c+1) x [r, r+1): TopDownMap.to_pixel's frame
            self._log("map/walkable", rr.Image(mask_rgb(tdmap)))
        plane = self._plane()
        radius = 0.08 * plane.per_m
        if reference is not None and len(reference):
            ref = plane.to_2d(reference)
            self._log("map/reference", rr.LineStrips2D([ref], colors=[style.REFERENCE_RGB], radii=[radius * 1.3],
                                                        labels=["reference"]))
        if goal is not None:
            g = plane.to_2d(goal)[0]
            self._log("map/goal", rr.Points2D([g], colors=[style.GOAL_RGB], radii=[radius * 3], labels=["goal"]))
            if success_radius:
                self._log("map/goal/success", rr.LineStrips2D([_circle(g, success_radius * plane.per_m)],
                                                               colors=[style.GOAL_RGB], radii=[radius * 0.5]))

    # ------------------------------------------------------------------ per step
    def log_observation(self, step: int, *, rgb: np.ndarray | None = None, depth: np.ndarray | None = None,
                        jpeg: bytes | None = None) -> None:
        """The panorama at ``step``: an RGB array (stored as JPEG) or JPEG bytes, and the depth."""
        rr = self.rr
        if jpeg is not None:
            self._log("erp/rgb", rr.EncodedImage(contents=bytes(jpeg), media_type="image/jpeg"), step=step)
        elif rgb is not None:
            self._log("erp/rgb", rr.Image(np.ascontiguousarray(rgb, dtype=np.uint8)).compress(
                jpeg_quality=self.jpeg_quality), step=step)
        if depth is not None:
            self._log("erp/depth", rr.DepthImage(_depth_m(depth), meter=1.0), step=step)

    def log_pose(self, step: int, position: Sequence[float], heading: float) -> None:
        """The agent at ``step`` (world position, heading / yaw in radians) and the path so far."""
        rr = self.rr
        plane = self._plane()
        p = plane.to_2d(position)[0]
        with self._lock:
            self._path2d.append(p)
            path = np.array(self._path2d)
        r = 0.08 * plane.per_m
        self._log("map/agent", rr.Points2D([p], colors=[style.EXECUTED_RGB], radii=[r * 2.5]), step=step)
        self._log("map/agent/heading", rr.Arrows2D(origins=[p], vectors=[plane.forward(heading) * HEADING_ARROW_M
                                                                           * plane.per_m],
                                                    colors=[style.START_RGB], radii=[r * 0.6]), step=step)
        if len(path) > 1:
            self._log("map/path", rr.LineStrips2D([path], colors=[style.EXECUTED_RGB], radii=[r]), step=step)

    def log_action(self, step: int, action: str) -> None:
        """The action executed from position ``step``."""
        self._log("agent/action", self.rr.TextLog(f"step {step}: {action}", level="INFO"), step=step)

    def log_scalar(self, step: int, entity: str, value: float) -> None:
        if value is not None and math.isfinite(float(value)):
            self._log(entity, self.rr.Scalars([float(value)]), step=step)

    def log_plan(self, step: int, actions: Sequence[str], uncertainty: Sequence[float], executed: int, *,
                 call: int | None = None, latency_s: float | None = None) -> None:
        """One policy call planned at ``step``: its actions, per-action uncertainty and prefix E."""
        rr = self.rr
        with self._lock:
            k = self.calls if call is None else int(call)
            self.calls += 1
        words = [str(a) for a in actions]
        glyphs = " ".join(_GLYPH.get(w, w) for w in words)
        text = f"call {k} at step {step}: executes E = {int(executed)} of H = {len(words)}: {glyphs}"
        if latency_s is not None:
            text += f" (latency {float(latency_s):.3f} s)"
        self._log("plan/actions", rr.TextLog(text, level="INFO"), step=step)
        unc = np.asarray([float(u) for u in uncertainty], dtype=np.float64)
        if unc.size:
            self._log("plan/uncertainty", rr.BarChart(unc), step=step)
            finite = unc[np.isfinite(unc)]
            if finite.size:
                self.log_scalar(step, "plan/uncertainty_mean", float(finite.mean()))
                self.log_scalar(step, "plan/uncertainty_max", float(finite.max()))
        self.log_scalar(step, "plan/executed", float(executed))
        if latency_s is not None:
            self.log_scalar(step, "plan/latency_s", float(latency_s))

    def log_event(self, step: int, text: str, level: str = "INFO") -> None:
        self._log("trial/events", self.rr.TextLog(text, level=level), step=step)

    # ------------------------------------------------------------------ end
    def close(self) -> Path:
        with self._lock:
            if self.closed:
                return self.path
            self.closed = True
        self.stream.flush()
        self.stream.disconnect()  # closes the file sink (writes the footer)
        return self.path

    def __enter__(self) -> RerunRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ----------------------------------------------------------------------------- episode replay
def record_episode(path: str | Path, rec: Any, sim: Any, states: Sequence[Any], tdmap: Any, *,
                   goal: Any = None, success_radius: float | None = None, erp_height: int = 240,
                   depth: bool = True, progress: Callable[[int, int, str], None] | None = None) -> dict:
    """Write the recording of one eval record: per position the re-rendered panorama (and depth),
    the pose and path on the map, the action; per policy call its plan. ``states`` are the
    record's poses (:func:`~.poses.record_states`). Returns ``{"path", "steps", "calls", "depth"}``."""
    n = len(rec.positions)
    plans: dict[int, list[tuple[int, dict]]] = {}
    for k, p in enumerate(rec.plans):
        plans.setdefault(int(p["step"]), []).append((k, p))
    with_depth = False
    with RerunRecorder(path, plane=MapPlane(tdmap), name=f"episode {rec.episode_id} · {rec.scene_id}") as r:
        r.log_scene(tdmap=tdmap, reference=rec.reference_locations, goal=goal, success_radius=success_radius,
                    instruction=rec.instruction)
        for i, st in enumerate(states):
            obs = sim.render_erp(erp_height, depth=depth, state=st)
            with_depth = with_depth or obs.depth is not None
            r.log_observation(i, rgb=obs.rgb, depth=obs.depth if depth else None)
            r.log_pose(i, rec.positions[i], st.heading)
            r.log_scalar(i, "agent/geodesic_to_goal", float(rec.geodesic_to_goal[i]))
            if i < len(rec.actions):
                a = rec.actions[i]
                r.log_action(i, ACTIONS[a] if 0 <= a < len(ACTIONS) else str(a))
            for k, p in plans.pop(i, []):
                _log_record_plan(r, i, k, p)
            if progress:
                progress(i + 1, n, "rerun")
        for s, rest in sorted(plans.items()):  # plans past the last position (a truncated record)
            for k, p in rest:
                _log_record_plan(r, s, k, p)
        calls = r.calls
    return {"path": r.path, "steps": len(states), "calls": calls, "depth": with_depth}


def _log_record_plan(r: RerunRecorder, step: int, k: int, p: dict) -> None:
    r.log_plan(step, p["actions"], p.get("uncertainty", []), int(p["executed"]), call=k,
               latency_s=p.get("latency_s"))

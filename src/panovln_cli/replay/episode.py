"""Replay one logged episode from its recorded poses (no policy): map, strip, case figure, video.

The run's ``config.resolved.yaml`` names the simulator backend, the scenes directory and the
ERP settings; the scene is loaded again and every panorama is re-rendered with
``render_erp(state=...)`` (the backends cache their ray grids, so only shading is paid per frame).
"""

from __future__ import annotations

import logging
import re
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataError, PanovlnError
from ..rundir import EpisodeRecord, RunDir
from ..sim.base import Simulator
from .poses import record_states

log = logging.getLogger(__name__)
Progress = Callable[[int, int, str], None]


def run_scenes_dir(run: RunDir) -> str:
    """Where the run's scenes live, resolved as ``panovln eval`` does: the benchmark's scenes
    directory (``<bench.synthetic_dir>/scenes`` for the synthetic benchmark, ``scene_datasets/``
    beside ``bench.data_dir`` for R2R-CE / RxR-CE), else ``sim.scenes_dir``."""
    from ..bench.paths import benchmark_paths

    try:
        return str(benchmark_paths(run.config.bench, run.config.bench.split, check=False).scenes_dir)
    except PanovlnError:
        return str(run.config.sim.scenes_dir)


def open_simulator(run: RunDir, scene_id: str, *, scenes_dir: str | None = None) -> Simulator:
    """Build the run's backend and load ``scene_id``; a missing scene is a :class:`DataError`."""
    from ..sim.base import make_simulator

    sim_cfg = run.config.sim
    root = str(scenes_dir) if scenes_dir is not None else run_scenes_dir(run)
    sim = make_simulator(sim_cfg, scenes_dir=root)
    try:
        sim.load_scene(scene_id)
    except (PanovlnError, OSError, ValueError) as exc:
        sim.close()
        where = scene_id if Path(scene_id).is_absolute() else str(Path(root) / scene_id)
        raise DataError(
            f"cannot load scene '{scene_id}' for the replay ({getattr(exc, 'what', exc)})",
            where=where,
            fix="pass --scenes-dir pointing at the scenes the run used (the eval "
            "resolved them from bench.* / sim.scenes_dir relative to its working "
            "directory)",
        ) from exc
    return sim


def choose_markers(rec: EpisodeRecord, n: int, steps: Sequence[int] | None = None) -> list[int]:
    """Indices into ``positions`` for the numbered observations: ``steps`` if given, else ``n``
    evenly spread over the policy-call observations (plus the final position), first and last kept."""
    last = len(rec.positions) - 1
    if steps:
        bad = [s for s in steps if not 0 <= int(s) <= last]
        if bad:
            raise DataError(
                f"marker step(s) {bad} outside the episode (0..{last})",
                where="--steps",
                fix=f"choose steps between 0 and {last}",
            )
        return sorted({int(s) for s in steps})
    cands = sorted({int(p["step"]) for p in rec.plans if 0 <= int(p["step"]) <= last} | {0, last})
    if len(cands) <= n:
        return cands
    pick = np.unique(np.round(np.linspace(0, len(cands) - 1, n)).astype(int))
    return [cands[i] for i in pick]


def _safe_name(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", s) or "episode"


def _strategy_label(run: RunDir) -> str:
    """The execution strategy as the video band names it (CGE, FIXED-k, RANDOM)."""
    return (
        str(run.cfg_value("cge.strategy", "cge")).upper()
        if run.cfg_value("cge.strategy") != "fixed"
        else f"fixed-{run.cfg_value('cge.fixed_k', '?')}"
    )


def _render_stills(sim: Any, states: list, idx: list[int], height: int,
                   timing: dict[str, float]) -> tuple[list[Any], list[str]]:
    """The panoramas at the marked positions and their captions."""
    t1 = time.perf_counter()
    panos = [sim.render_erp(height, depth=False, state=states[i]).rgb for i in idx]
    timing["render_stills_s"] = time.perf_counter() - t1
    return panos, [f"step {i}" for i in idx]


def _write_figures(out_dir: Path, rec: Any, tdmap: Any, goal: Any, success_r: float, marks: list, panos: list,
                   captions: list[str], title: str, rc: Any, case: bool) -> dict[str, Any]:
    """``topdown.png``, ``strip.png`` and (``case``) ``case.png``: their paths by name."""
    from . import strip, topdown

    out: dict[str, Any] = {}
    out["topdown"] = topdown.render_topdown(
        out_dir / "topdown.png",
        tdmap,
        rec.positions,
        rec.reference_locations,
        goal=goal,
        success_radius=success_r,
        markers=marks,
        title=title,
        dpi=rc.dpi,
    )["path"]
    out["strip"] = strip.render_strip(
        out_dir / "strip.png",
        panos,
        [m[0] for m in marks],
        rec.instruction,
        rec.metrics,
        captions=captions,
        title=title,
        dpi=rc.dpi,
    )
    if case:
        out["case"] = strip.render_case(
            out_dir / "case.png",
            tdmap,
            rec.positions,
            rec.reference_locations,
            goal,
            success_r,
            marks,
            panos,
            rec.instruction,
            rec.metrics,
            captions=captions,
            title=title,
            dpi=rc.dpi,
        )["path"]
    return out


def _write_video(out_dir: Path, rec: Any, sim: Any, states: list, tdmap: Any, goal: Any, success_r: float,
                 h_video: int, fps: float, strategy: str, rc: Any, progress: Progress | None,
                 timing: dict[str, float]) -> dict[str, Any]:
    """``video.mp4`` (one frame per position, the map inset); its timings go into ``timing``."""
    from . import topdown
    from . import video as video_mod

    out: dict[str, Any] = {}
    t3 = time.perf_counter()
    raster = topdown.MapRaster(
        tdmap,
        rec.positions,
        rec.reference_locations,
        goal=goal,
        success_radius=success_r,
        max_size=int(h_video * rc.inset_fraction),
    )
    frames = (sim.render_erp(h_video, depth=False, state=s).rgb for s in states)
    v = video_mod.write_episode_video(
        out_dir / "video.mp4",
        rec,
        frames,
        [s.heading for s in states],
        raster,
        erp_height=h_video,
        fps=fps,
        strategy=strategy,
        progress=progress,
    )
    timing["video_s"] = time.perf_counter() - t3
    timing.update({f"video_{k}": v for k, v in v["timing"].items()})
    out["video"] = v["path"]
    out["frames"] = v["frames"]
    out["frame_size"] = v["size"]
    return out


def _write_rerun(rerun: str | Path, rec: Any, sim: Any, states: list, tdmap: Any, goal: Any, success_r: float,
                 h_still: int, progress: Progress | None, timing: dict[str, float]) -> dict[str, Any]:
    from .rerun_log import record_episode

    out: dict[str, Any] = {}
    t4 = time.perf_counter()
    rr_res = record_episode(rerun, rec, sim, states, tdmap, goal=goal, success_radius=success_r,
                            erp_height=h_still, progress=progress)
    timing["rerun_s"] = time.perf_counter() - t4
    out["rerun"] = rr_res["path"]
    out["rerun_steps"] = rr_res["steps"]
    return out


def replay_episode(
    run: RunDir | str | Path,
    episode_id: str | int,
    out: str | Path | None = None,
    *,
    sim: Simulator | None = None,
    scenes_dir: str | None = None,
    video: bool | None = None,
    markers: int | None = None,
    steps: Sequence[int] | None = None,
    erp_height: int | None = None,
    video_erp_height: int | None = None,
    fps: float | None = None,
    replay_cfg: Any = None,
    progress: Progress | None = None,
    case: bool = True,
    rerun: str | Path | None = None,
) -> dict:
    """Write ``topdown.png``, ``strip.png``, ``case.png`` (and ``video.mp4``) for one episode.

    ``case=False`` skips the case figure (the HTML report shows the map and the strip instead).
    ``rerun``: also write that Rerun recording (:mod:`.rerun_log`; the optional ``rerun-sdk``),
    one entry per position with the panorama re-rendered at ``erp_height`` and its depth.

    Returns a dict of written paths plus ``"timing"`` (seconds per phase) and ``"frames"``.
    """
    from ..config.sections.replay import ReplayConfig

    if rerun is not None:
        from .rerun_log import import_rerun

        import_rerun()  # a missing extra fails before any rendering
    run = run if isinstance(run, RunDir) else RunDir(run)
    rec = run.episode(episode_id)
    rc = replay_cfg or _run_replay_cfg(run) or ReplayConfig()
    video = rc.video if video is None else video
    n_markers = markers or rc.markers
    h_still = erp_height or rc.erp_height
    h_video = video_erp_height or rc.video_erp_height
    fps = fps or rc.fps
    out_dir = Path(out) if out is not None else run.path / "replay" / _safe_name(rec.episode_id)
    out_dir.mkdir(parents=True, exist_ok=True)
    success_r = float(run.cfg_value("eval.success_distance_m", 3.0))
    turn_deg = float(run.cfg_value("sim.turn_angle_deg", 15.0))
    strategy = _strategy_label(run)

    timing: dict[str, float] = {}
    t0 = time.perf_counter()
    own_sim = sim is None
    if own_sim:
        sim = open_simulator(run, rec.scene_id, scenes_dir=scenes_dir)
    elif sim.scene_id != rec.scene_id:
        sim.load_scene(rec.scene_id)
    timing["load_scene_s"] = time.perf_counter() - t0
    try:
        states = record_states(rec, turn_deg)
        tdmap = sim.topdown_map()
        goal = rec.goal_position
        idx = choose_markers(rec, n_markers, steps)
        marks = [(k + 1, rec.positions[i]) for k, i in enumerate(idx)]
        panos, captions = _render_stills(sim, states, idx, h_still, timing)
        t2 = time.perf_counter()
        title = f"episode {rec.episode_id} · {rec.scene_id}"
        result: dict[str, Any] = {"episode_id": rec.episode_id, "markers": idx}
        result.update(_write_figures(out_dir, rec, tdmap, goal, success_r, marks, panos, captions, title, rc,
                                     case))
        timing["figures_s"] = time.perf_counter() - t2
        if video:
            result.update(_write_video(out_dir, rec, sim, states, tdmap, goal, success_r, h_video, fps,
                                       strategy, rc, progress, timing))
        if rerun is not None:
            result.update(_write_rerun(rerun, rec, sim, states, tdmap, goal, success_r, h_still, progress,
                                       timing))
        result["timing"] = timing
        return result
    finally:
        if own_sim:
            sim.close()


def _run_replay_cfg(run: RunDir) -> Any:
    try:
        return run.config.replay
    except PanovlnError as exc:  # an old or foreign config: replay defaults are fine
        log.info("using replay defaults: %s", exc)
        return None

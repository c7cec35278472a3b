"""``panovln replay RUN --html``: a static, offline HTML report of an eval run.

Layout (everything relative, opens from the file system)::

    RUN/report/index.html           config, summary, sortable/filterable table of all episodes
    RUN/report/ep/<id>/index.html   map, panorama strip, per-call plans (E, uncertainties), video
    RUN/report/ep/<id>/topdown.png, strip.png, thumb.png (, video.mp4 with video=True)

The report is built in a temporary folder beside its target and renamed into place at the end,
so an interrupted build never leaves a half-written report (the previous one stays until then).
Only ``episodes`` (a number, ``failures`` or ``all``) episodes are rendered; the table lists all.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import ConfigError, DataError, PanovlnError
from ..rundir import EpisodeRecord, RunDir
from . import report_html
from .episode import _run_replay_cfg, _safe_name, open_simulator, replay_episode

log = logging.getLogger(__name__)
Progress = Callable[[int, int, str], None]
DEFAULT_EPISODES = 20
THUMB_PX = 160


def parse_episode_bound(value: str | int | None) -> int | str:
    """``--episodes``: a positive number, ``failures`` or ``all`` (default :data:`DEFAULT_EPISODES`)."""
    if value is None:
        return DEFAULT_EPISODES
    s = str(value).strip().lower()
    if s in ("all", "failures"):
        return s
    try:
        n = int(s)
    except ValueError:
        n = 0
    if n < 1:
        raise ConfigError(
            f"--episodes {value!r} is not a positive number, 'failures' or 'all'",
            where="--episodes",
            fix="pass e.g. --episodes 20, --episodes failures or --episodes all",
        )
    return n


def select_episodes(records: list[EpisodeRecord], bound: int | str) -> list[EpisodeRecord]:
    if bound == "all":
        return list(records)
    if bound == "failures":
        return [r for r in records if not r.metrics.get("success")]
    return list(records[: int(bound)])


def _unique_dirs(records: list[EpisodeRecord]) -> dict[str, str]:
    """Episode id -> a file-system-safe folder name, unique even when safe names collide."""
    out: dict[str, str] = {}
    used: set[str] = set()
    for r in records:
        base = name = _safe_name(r.episode_id)
        k = 1
        while name.lower() in used:
            k += 1
            name = f"{base}-{k}"
        used.add(name.lower())
        out[r.episode_id] = name
    return out


def _summary(run: RunDir, records: list[EpisodeRecord]) -> tuple[dict, str | None]:
    try:
        return run.summary(), None
    except DataError:
        from ..metrics.nav import metrics_of_record, summarize

        succ = float(run.cfg_value("eval.success_distance_m", 3.0))
        s = summarize([metrics_of_record(r.raw, success_distance=succ) for r in records], str(run.path))
        return s.to_json(), "no summary.json (the run has not finished): recomputed from the records"


def _thumbnail(sim: Any, rec: EpisodeRecord, success_r: float, dst: Path) -> None:
    """A clean map (no axes, legend or title) with the executed path, reference and goal."""
    import io

    from PIL import Image

    from ..fileio import atomic_write_bytes
    from .topdown import MapRaster

    raster = MapRaster(
        sim.topdown_map(),
        rec.positions,
        rec.reference_locations,
        goal=rec.goal_position,
        success_radius=success_r,
        max_size=THUMB_PX,
    )
    buf = io.BytesIO()
    Image.fromarray(raster.frame(len(rec.positions) - 1)).save(buf, format="PNG", optimize=True)
    atomic_write_bytes(dst, buf.getvalue())


def _metrics(rec: EpisodeRecord) -> dict[str, Any]:
    m = dict(rec.metrics)
    if "collisions" in rec.raw:
        m["collisions"] = rec.raw["collisions"]
    m.setdefault("steps", len(rec.actions))
    m.setdefault("calls", len(rec.plans))
    return m


def _existing_video(run: RunDir, rec: EpisodeRecord, page_dir: Path) -> str | None:
    """A video made earlier by ``panovln replay RUN --episode ID --video``, relative to the page."""
    v = run.path / "replay" / _safe_name(rec.episode_id) / "video.mp4"
    if v.is_file():
        return Path(os.path.relpath(v.resolve(), page_dir.resolve())).as_posix()
    return None


def build_report(
    run: RunDir | str | Path,
    out: str | Path | None = None,
    *,
    episodes: int | str | None = None,
    video: bool = False,
    scenes_dir: str | None = None,
    replay_cfg: Any = None,
    progress: Progress | None = None,
) -> dict:
    """Write the report; returns ``{"index", "rendered", "episodes", "out"}``.

    ``progress(done, total, info)`` is called after each rendered episode (``total`` = rendered).
    """
    from ..config.sections.replay import ReplayConfig

    run = run if isinstance(run, RunDir) else RunDir(run)
    bound = parse_episode_bound(episodes)
    rc = replay_cfg or _run_replay_cfg(run) or ReplayConfig()
    records = list(run.iter_records())
    chosen = select_episodes(records, bound)
    dirs = _unique_dirs(records)
    target = Path(out) if out is not None else run.path / "report"
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
    try:
        rendered = _render_episodes(run, chosen, dirs, tmp, target, rc, video, scenes_dir, progress)
        _write_index(run, records, dirs, rendered, tmp)
        _swap_into_place(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"index": target / "index.html", "rendered": len(rendered), "episodes": len(records), "out": target}


def _render_episodes(
    run: RunDir,
    chosen: list[EpisodeRecord],
    dirs: dict[str, str],
    tmp: Path,
    target: Path,
    rc: Any,
    video: bool,
    scenes_dir: str | None,
    progress: Progress | None,
) -> dict[str, dict]:
    """Render maps/strips (and videos) of ``chosen``, one simulator per scene; write their pages."""
    rendered: dict[str, dict] = {}
    success_r = float(run.cfg_value("eval.success_distance_m", 3.0))
    order = sorted(range(len(chosen)), key=lambda i: (chosen[i].scene_id, i))  # one scene load per scene
    sim = None
    try:
        for done, i in enumerate(order, 1):
            rec = chosen[i]
            if sim is None or sim.scene_id != rec.scene_id:
                if sim is not None:
                    sim.close()
                    sim = None
                sim = open_simulator(run, rec.scene_id, scenes_dir=scenes_dir)
            d = tmp / "ep" / dirs[rec.episode_id]
            res = replay_episode(run, rec.episode_id, d, sim=sim, video=video, replay_cfg=rc, case=False)
            _thumbnail(sim, rec, success_r, d / "thumb.png")
            rendered[rec.episode_id] = {"video": "video.mp4" if "video" in res else None}
            if progress is not None:
                progress(done, len(chosen), f"episode {rec.episode_id}")
    finally:
        if sim is not None:
            sim.close()
    ids = [r.episode_id for r in chosen]
    title = run.path.resolve().name
    for k, rec in enumerate(chosen):
        d = tmp / "ep" / dirs[rec.episode_id]
        vid = rendered[rec.episode_id]["video"] or _existing_video(run, rec, target / "ep" / dirs[rec.episode_id])
        prev_id = ids[k - 1] if k > 0 else None
        next_id = ids[k + 1] if k + 1 < len(ids) else None
        html = report_html.episode_page(
            run_title=title,
            episode_id=rec.episode_id,
            scene=rec.scene_id,
            instruction=rec.instruction,
            metrics=_metrics(rec),
            stop_called=rec.stop_called,
            images={"topdown": "topdown.png", "strip": "strip.png"},
            video=vid,
            plans=rec.plans,
            index_href="../../index.html",
            prev_href=f"../{dirs[prev_id]}/index.html" if prev_id else None,
            next_href=f"../{dirs[next_id]}/index.html" if next_id else None,
        )
        from ..fileio import atomic_write_text

        atomic_write_text(d / "index.html", html)
    return rendered


def _write_index(
    run: RunDir, records: list[EpisodeRecord], dirs: dict[str, str], rendered: dict[str, dict], tmp: Path
) -> None:
    from ..fileio import atomic_write_text

    summary, note = _summary(run, records)
    rows = []
    for rec in records:
        d = dirs[rec.episode_id]
        done = rec.episode_id in rendered
        rows.append(
            {
                "episode_id": rec.episode_id,
                "scene": rec.scene_id,
                "metrics": _metrics(rec),
                "stop_called": rec.stop_called,
                "page": f"ep/{d}/index.html" if done else None,
                "thumb": f"ep/{d}/thumb.png" if done else None,
            }
        )
    numeric = bool(records) and all(_is_number(r.episode_id) for r in records)
    try:
        config_yaml = run._config_path().read_text()
    except (PanovlnError, OSError) as exc:
        config_yaml = f"(config unavailable: {exc})"
    html = report_html.index_page(
        title=f"panovln run {run.path.resolve().name}",
        run_path=str(run.path),
        meta=run.meta,
        summary=summary,
        summary_note=note,
        config_yaml=config_yaml,
        rows=rows,
        numeric_ids=numeric,
        rendered=len(rendered),
    )
    atomic_write_text(tmp / "index.html", html)


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _swap_into_place(tmp: Path, target: Path) -> None:
    """Rename the finished build onto ``target`` (the old report is removed only afterwards)."""
    if target.exists() and not target.is_dir():
        raise DataError(
            "the report target exists and is not a directory",
            where=str(target),
            fix="remove it or pass another --out",
        )
    old = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
        os.rmdir(old)
        os.replace(target, old)
    os.replace(tmp, target)
    os.chmod(target, 0o777 & ~_umask())
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _umask() -> int:
    from ..fileio import _umask as umask

    return umask()

"""``evaluate()``: one eval run into a run directory (DESIGN §4.2) — single process, local
workers, or one rank of a torchrun/SLURM job; resumable.

Re-running into the same directory skips the episodes that already have a record; the episode
list is sharded over all episodes (not only the pending ones), so every rank computes the same
partition whenever it starts. Whoever finds every episode recorded merges the records in episode
order into ``episodes.jsonl`` (atomically) and writes ``summary.json`` from them, so a run killed
at any moment and re-run gives the same ``summary.json`` as an uninterrupted run.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..bench import load_episodes
from ..config import LoadedConfig, config_to_yaml
from ..fileio import JsonlAppender, atomic_write_json, atomic_write_text
from ..metrics.nav import RunSummary, summarize
from ..policy.base import build_policy
from ..rundir import (
    EPISODES_FILE,
    META_FILE,
    SUMMARY_FILE,
    check_resumable,
    ordered,
    prepare_run_dir,
    rank_file,
    read_records,
    remove_rank_files,
    write_merged,
)
from ..sim.base import build_simulator
from .distributed import detect_world, spawn_workers
from .sharding import check_unique_ids, pending, shard_episodes

log = logging.getLogger(__name__)
Progress = Callable[[int, int, str], None]
CURRENT_CONFIG = ".config.workers.yaml"  # the config local workers load (this invocation's)
BATCH_SCENE_CACHE = 3  # scenes a batched run keeps loaded (episodes in flight run in scene order)


@dataclass
class EvalResult:
    run_dir: Path
    summary: RunSummary | None  # None while other ranks are still running
    done: int
    total: int
    rank: int = 0
    world: int = 1


# ---- building blocks ----------------------------------------------------------------------------

def build_runner(cfg: Any, scenes_dir: str | None) -> Any:
    from ..cge import make_strategy
    from ..policy.base import policy_render_height
    from .runner import EpisodeRunner

    policy = build_policy(cfg)
    # the simulator renders at the size the policy declares (its geometry encoder's input, 1036x518),
    # so a habitat ERP sensor is configured at that resolution rather than resized up to it
    height = policy_render_height(policy, cfg.sim.erp_height)
    if height != cfg.sim.erp_height:
        cfg = cfg.model_copy(update={"sim": cfg.sim.model_copy(update={"erp_height": height})})
    return EpisodeRunner(build_simulator(cfg.sim, scenes_dir), policy, make_strategy(cfg.cge), cfg)


def finalize(run_dir: Path, episodes: Sequence[Any], *, cleanup: bool) -> RunSummary | None:
    """Merge the records in episode order and write summary.json once every episode is done."""
    ids = [str(ep.episode_id) for ep in episodes]
    records = read_records(run_dir)
    if any(i not in records for i in ids):
        return None
    merged = ordered(records, ids)
    write_merged(run_dir, merged)
    if cleanup:
        remove_rank_files(run_dir)
    chosen = [records[i] for i in ids]
    summary = summarize(chosen, run=str(run_dir))
    atomic_write_json(run_dir / SUMMARY_FILE, summary.to_json())
    return summary


def running_info(records: Sequence[dict]) -> str:
    if not records:
        return ""
    n = len(records)
    sr = 100.0 * sum(bool(r.get("success")) for r in records) / n
    spl = 100.0 * sum(float(r.get("spl") or 0.0) for r in records) / n
    return f"SR {sr:.1f}  SPL {spl:.1f}"


def running_metrics(records: Sequence[dict]) -> dict[str, float]:
    """The tracker's running values: SR / SPL (%) over the episodes finished so far."""
    n = max(1, len(records))
    return {"eval/SR": 100.0 * sum(bool(r.get("success")) for r in records) / n,
            "eval/SPL": 100.0 * sum(float(r.get("spl") or 0.0) for r in records) / n,
            "eval/episodes": float(len(records))}


def _open_tracker(cfg: Any, run_dir: Path) -> Any:
    from ..tracking import open_tracker

    kind = getattr(cfg.eval, "tracker", "none")
    if kind == "none":
        return None
    return open_tracker(kind, run_dir, job="eval", project=cfg.eval.tracker_project,
                        config=cfg.model_dump(mode="json"))


def evaluate(loaded: LoadedConfig, out: str | Path, *, progress: Progress | None = None,
             command: list[str] | None = None, environ: dict | None = None,
             data_progress: Progress | None = None) -> EvalResult:
    from ..tracking import require_tracker

    cfg = loaded.config
    run_dir = Path(out)
    rank, world, launcher = detect_world(environ)
    require_tracker(cfg.eval.tracker, "eval")  # before the benchmark is built or a model loaded
    episodes, scenes_dir = load_episodes(cfg, progress=data_progress, build=rank == 0)
    check_unique_ids(episodes, cfg.bench.dataset or f"{cfg.bench.name}/{cfg.bench.split}")
    check_resumable(run_dir, cfg)
    if rank == 0 and not (run_dir / META_FILE).exists():
        prepare_run_dir(run_dir, loaded, command=command)
    run_dir.mkdir(parents=True, exist_ok=True)

    done_records = read_records(run_dir)
    ids = {str(ep.episode_id) for ep in episodes}
    seen = [r for k, r in done_records.items() if k in ids]
    seen_ids = {r["episode_id"] for r in seen}
    total = len(episodes)
    if rank == 0 and len(seen) < total:  # a summary of fewer episodes would be stale
        (run_dir / SUMMARY_FILE).unlink(missing_ok=True)

    tracker = _open_tracker(cfg, run_dir) if rank == 0 else None

    def tick(new: list[dict]) -> None:
        fresh = [r for r in new if str(r.get("episode_id")) in ids and str(r["episode_id"]) not in seen_ids]
        for r in fresh:
            seen_ids.add(str(r["episode_id"]))
        seen.extend(fresh)
        if progress is not None and fresh:
            progress(len(seen), total, running_info(seen))
        if tracker is not None and fresh:
            tracker.log(running_metrics(seen), len(seen))

    if progress is not None:
        progress(len(seen), total, running_info(seen))

    try:
        workers = local_workers(cfg, world)
        if world > 1:  # one rank of torchrun / SLURM
            mine = pending(shard_episodes(episodes, rank, world), done_records)
            _run_local(cfg, scenes_dir, mine, rank_file(run_dir, rank), lambda r: tick([r]))
            summary = finalize(run_dir, episodes, cleanup=False)
            if summary is None:
                log.info("rank %d/%d (%s) finished its share; the last rank to finish writes %s",
                         rank, world, launcher, SUMMARY_FILE)
        elif workers > 1 and len(pending(episodes, done_records)) > 1:
            atomic_write_text(run_dir / CURRENT_CONFIG, config_to_yaml(worker_config(cfg, workers)))
            spawn_workers(run_dir, workers, on_records=tick)
            summary = finalize(run_dir, episodes, cleanup=True)
        else:
            mine = pending(episodes, done_records)
            _run_local(cfg, scenes_dir, mine, run_dir / EPISODES_FILE, lambda r: tick([r]))
            summary = finalize(run_dir, episodes, cleanup=True)
        if tracker is not None and summary is not None:
            tracker.summary({f"eval/{k}": v for k, v in summary.to_json().items()})
    finally:
        if tracker is not None:
            tracker.finish()
    return EvalResult(run_dir, summary, len(seen), total, rank, world)


def local_workers(cfg: Any, world: int) -> int:
    """Local worker processes of this invocation: ``eval.workers``, or 1 inside a torchrun/SLURM rank."""
    return int(cfg.eval.workers) if world == 1 else 1


def worker_config(cfg: Any, workers: int) -> Any:
    """The config each of ``workers`` local processes runs: unless ``sim.threads`` is set, the cores
    are shared out (one process's ray caster already uses every core; N of them would oversubscribe)."""
    if cfg.sim.threads is not None:
        return cfg
    threads = max(1, (os.cpu_count() or 1) // workers)
    return cfg.model_copy(update={"sim": cfg.sim.model_copy(update={"threads": threads})})


def _run_local(cfg: Any, scenes_dir: str | None, episodes: Sequence[Any], path: Path,
               on_record: Callable[[dict], None]) -> None:
    if not episodes:
        return
    from .runner import run_episodes

    batch = int(cfg.eval.batch)
    if batch > 1 and len(episodes) > 1 and cfg.sim.scene_cache < BATCH_SCENE_CACHE:
        # episodes in flight straddle a scene boundary: keep both scenes (and one more) loaded
        cfg = cfg.model_copy(update={"sim": cfg.sim.model_copy(update={"scene_cache": BATCH_SCENE_CACHE})})
    runner = build_runner(cfg, scenes_dir)
    try:
        with JsonlAppender(path, fsync=cfg.eval.fsync) as log_file:
            run_episodes(runner, episodes, log_file.write, on_record, batch=batch)
    finally:
        close = getattr(runner.sim, "close", None)
        if close is not None:
            close()


def run_worker(run_dir: str | Path, rank: int, world: int, overrides: Sequence[str] = ()) -> None:
    """Entry of a local worker process: rank ``rank`` of ``world`` over the run's saved config."""
    from ..config import load_config

    run_dir = Path(run_dir)
    loaded = load_config(str(run_dir / CURRENT_CONFIG), list(overrides))
    cfg = loaded.config
    episodes, scenes_dir = load_episodes(cfg)
    check_unique_ids(episodes, cfg.bench.dataset or f"{cfg.bench.name}/{cfg.bench.split}")
    done = read_records(run_dir)
    mine = pending(shard_episodes(episodes, rank, world), done)
    parent = os.getppid()

    def orphan_guard(_rec: dict) -> None:  # the parent was killed: stop after this episode
        if os.getppid() != parent:
            raise SystemExit(1)

    _run_local(cfg, scenes_dir, mine, rank_file(run_dir, rank), orphan_guard)

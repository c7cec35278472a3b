"""Recompute a run's metrics from its records alone (no simulator) and check them.

``recompute_run(RUN)`` reads ``RUN/episodes.jsonl`` (plus any rank files of an unfinished
distributed run), recomputes every per-episode metric from the traces, aggregates them like
``summary.json`` and lists every disagreement with the values recorded at run time. The
benchmark, success distance, DTW method and strategy label come from ``RUN/config.resolved.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..config.sections.eval import SUCCESS_DISTANCE_M
from ..errors import DataError
from ..fileio import read_jsonl
from .nav import DtwMethod, compare_metrics, metrics_of_record, summarize
from .tables import RunRow


@dataclass
class RunCheck:
    row: RunRow
    mismatches: list[str] = field(default_factory=list)  # "episode 3: spl: recorded …, recomputed …"
    notes: list[str] = field(default_factory=list)
    # per episode, in record order: the recomputed metrics plus episode_id, scene_id and instruction
    # (what the bootstrap intervals and the paired comparison resample)
    episodes: list[dict] = field(default_factory=list)


def _run_config(run_dir: Path) -> dict:
    p = run_dir / "config.resolved.yaml"
    if not p.exists():
        return {}
    try:
        return yaml.safe_load(p.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        raise DataError(f"cannot read the run config: {exc}", where=str(p)) from exc


def strategy_label(cfg: dict) -> str:
    """The paper's row label for the run's execution strategy, e.g. 'Fixed: 6 actions'."""
    from ..cge import describe, make_strategy
    from ..config.sections.cge import CgeConfig

    try:
        return describe(make_strategy(CgeConfig(**(cfg.get("cge") or {}))))
    except (TypeError, ValueError):  # an old or foreign config: fall back to the strategy name
        return str((cfg.get("cge") or {}).get("strategy", "?"))


def _records(path: Path) -> tuple[list[dict], Path]:
    from ..rundir import read_records, validate_record

    if path.is_file():
        recs = [validate_record(r, f"{path}:{i}") for i, r in enumerate(read_jsonl(path), 1)]
        return recs, path.parent
    if not path.is_dir():
        raise DataError(f"no eval run at {path}", where=str(path),
                        fix="pass a run directory written by 'panovln eval' (or its episodes.jsonl)")
    recs = list(read_records(path).values())
    if not recs:
        raise DataError("the run has no episode records yet", where=str(path / "episodes.jsonl"),
                        fix="run 'panovln eval --out " + str(path) + "' (it resumes where it stopped)")
    return recs, path


def _count_notes(run_dir: Path, n: int) -> list[str]:
    """Say so when episodes.jsonl holds fewer/more records than summary.json counted (a torn or
    edited log): the table is then over other episodes than the run's summary."""
    from ..fileio import read_json

    try:
        counted = read_json(run_dir / "summary.json").get("episodes")
    except (DataError, AttributeError):
        return ["summary.json is unreadable: metrics over the records alone"]
    if isinstance(counted, int) and counted != n:
        return [f"episodes.jsonl holds {n} episode record(s) but summary.json counted {counted} (a torn or "
                f"edited log?); re-run the same 'panovln eval --out {run_dir}' to redo the missing ones"]
    return []


def dtw_choice(loaded: Any, dtw: DtwMethod | None = None) -> DtwMethod | None:
    """The DTW method to recompute nDTW/SDTW with: ``dtw`` (``--dtw``) when given; else the config's
    ``eval.dtw`` when the user chose it (a preset or config file, or a ``--set eval.dtw=…``); else
    ``None``: each run's own ``eval.dtw`` (what it was evaluated with). ``loaded``: a
    :class:`~panovln_cli.config.loader.LoadedConfig`."""
    if dtw is not None:
        return dtw
    chosen = bool(loaded.chain) or any(o.split("=", 1)[0].strip() == "eval.dtw" for o in loaded.overrides)
    return loaded.config.eval.dtw if chosen else None


def recompute_run(run: str | Path, *, dtw: DtwMethod | None = None, tolerance: float = 1e-6) -> RunCheck:
    path = Path(run)
    records, run_dir = _records(path)
    cfg = _run_config(run_dir)
    ev = cfg.get("eval") or {}
    d_succ = float(ev.get("success_distance_m", SUCCESS_DISTANCE_M))
    run_dtw = ev.get("dtw", "exact")
    method: Any = dtw or run_dtw
    mets, bad, notes = [], [], []
    for rec in records:
        m = metrics_of_record(rec, success_distance=d_succ, dtw=method)
        mets.append({"episode_id": str(rec["episode_id"]), "scene_id": rec.get("scene_id"),
                     "instruction": rec.get("instruction"), **m})
        recorded = dict(rec)
        if method != run_dtw:  # nDTW/SDTW were recorded with the other method: nothing to compare
            recorded.pop("ndtw", None)
            recorded.pop("sdtw", None)
        for msg in compare_metrics(recorded, m, tol=tolerance):
            bad.append(f"episode {rec['episode_id']}: {msg}")
    if method != run_dtw:
        notes.append(f"nDTW recomputed with {method} (the run used {run_dtw})")
    summary = summarize(mets, run=str(run))
    if not (run_dir / "summary.json").exists() and path.is_dir():
        notes.append("the run is not finished (no summary.json): metrics over the episodes done so far")
    elif path.is_dir():
        notes += _count_notes(run_dir, len(records))
    bench = str((cfg.get("bench") or {}).get("name", "synthetic"))
    return RunCheck(RunRow(str(run), bench, strategy_label(cfg) if cfg else path.name, summary), bad, notes, mets)

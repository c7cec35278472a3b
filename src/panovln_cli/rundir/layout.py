"""The files of a run directory (DESIGN §4.2), setting one up, and whether a run may be resumed.

``RUN/config.resolved.yaml`` + ``RUN/meta.json`` are written by :func:`prepare_run_dir` (eval, train,
build-data and serve-robot runs alike); an eval run adds ``episodes.jsonl`` (the canonical, merged
log), one ``episodes.rank-R.jsonl`` per rank while a distributed run is at work, and ``summary.json``.
"""

from __future__ import annotations

import datetime as _dt
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import yaml

from .. import __version__
from ..config import LoadedConfig, config_to_yaml
from ..errors import ConfigError, DataError
from ..fileio import atomic_write_json, atomic_write_text

CONFIG_FILE = "config.resolved.yaml"
META_FILE = "meta.json"
EPISODES_FILE = "episodes.jsonl"
SUMMARY_FILE = "summary.json"
RANK_GLOB = "episodes.rank-*.jsonl"

# config keys that may change between a run and its resumption (they do not change results)
RESUME_FREE_KEYS = ("eval.workers", "eval.batch", "eval.tracker", "eval.tracker_project", "sim.scene_cache", "bench.episodes", "sim.threads", "eval.fsync", "policy.device")
RESUME_FREE_SECTIONS = ("train", "data", "robot", "replay", "geometry_pretrain")  # evaluation never reads them


def rank_file(run_dir: str | Path, rank: int) -> Path:
    return Path(run_dir) / f"episodes.rank-{rank}.jsonl"


def record_files(run_dir: str | Path) -> list[Path]:
    """``episodes.jsonl`` plus the per-rank files of a distributed run still in progress."""
    run_dir = Path(run_dir)
    files = [run_dir / EPISODES_FILE] if (run_dir / EPISODES_FILE).is_file() else []
    return files + sorted(run_dir.glob(RANK_GLOB))


def git_revision(cwd: Path | None = None) -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], check=False, capture_output=True, text=True, timeout=5,
                             cwd=cwd or Path(__file__).resolve().parent)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def prepare_run_dir(out: str | Path, loaded: LoadedConfig, *, command: list[str] | None = None) -> Path:
    """Create ``out`` and write the resolved config and run metadata (atomically)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / CONFIG_FILE, config_to_yaml(loaded.config))
    meta = {
        "package": "panovln",
        "version": __version__,
        "git_revision": git_revision(),
        "command": command if command is not None else sys.argv,
        "start_time": _dt.datetime.now(_dt.timezone.utc).isoformat(),
        "host": socket.gethostname(),
        "python": sys.version.split()[0],
        "config_chain": list(loaded.chain),
        "overrides": list(loaded.overrides),
    }
    atomic_write_json(out / META_FILE, meta)
    return out


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def check_resumable(run_dir: Path, cfg: Any) -> None:
    """Refuse to mix episodes of another configuration into an existing run directory."""
    old_path = run_dir / CONFIG_FILE
    if not old_path.exists() or not any(run_dir.glob("episodes*.jsonl")):
        return
    try:
        old = _flat(yaml.safe_load(old_path.read_text()) or {})
    except yaml.YAMLError as exc:
        raise DataError(f"cannot read the existing run config: {exc}", where=str(old_path)) from exc
    new = _flat(yaml.safe_load(config_to_yaml(cfg)))
    defaults = _flat(yaml.safe_load(config_to_yaml(type(cfg)())))
    diff = sorted(k for k in set(old) | set(new)
                  if k not in RESUME_FREE_KEYS and old.get(k) != new.get(k) and k not in ("name", "description")
                  and k.split(".")[0] not in RESUME_FREE_SECTIONS
                  # a key a newer panovln added (absent from the old file) at its default changes nothing
                  and not (k not in old and k in defaults and new.get(k) == defaults[k]))
    if diff:
        shown = ", ".join(f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in diff[:6])
        raise ConfigError(f"--out {run_dir} holds a run with a different configuration ({shown}"
                          f"{' …' if len(diff) > 6 else ''})", where=str(old_path),
                          fix="use a new --out directory, or the same settings to resume that run")

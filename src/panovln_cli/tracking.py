"""Experiment tracking for ``train`` and ``eval``: ``none`` (default), ``tensorboard`` or ``wandb``.

Both backends are optional extras imported only when chosen (``pip install "panovln[tensorboard]"``
/ ``"panovln[wandb]"``); a missing one is a :class:`MissingDependencyError` naming the extra.
W&B honours its environment (``WANDB_MODE=offline`` logs without a network, ``WANDB_PROJECT``,
``WANDB_DIR`` …). The run directory records what was tracked in ``RUN/tracker.json``
(``{"tracker", "run_id", "project", "dir", "url"}``); a resumed run continues the same W&B run.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Self

from .errors import ConfigError, MissingDependencyError
from .fileio import atomic_write_json, read_json

log = logging.getLogger(__name__)
TRACKERS = ("none", "tensorboard", "wandb")
TRACKER_FILE = "tracker.json"
TB_DIR = "tensorboard"


def _scalars(values: Mapping[str, Any], prefix: str = "") -> dict[str, float]:
    """Finite numbers of ``values`` (nested dicts flattened with ``/``), bools as 0/1."""
    out: dict[str, float] = {}
    for k, v in values.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_scalars(v, key + "/"))
        elif isinstance(v, (bool, int, float)) and not isinstance(v, str):
            f = float(v)
            if math.isfinite(f):
                out[key] = f
    return out


class Tracker:
    """The ``none`` tracker and the interface: ``log(values, step)``, ``summary(values)``, ``finish()``."""

    kind = "none"
    run_id: str | None = None

    def log(self, values: Mapping[str, Any], step: int) -> None:
        pass

    def summary(self, values: Mapping[str, Any]) -> None:
        pass

    def finish(self) -> None:
        pass

    def record(self) -> dict[str, Any]:
        return {"tracker": self.kind, "run_id": self.run_id}

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.finish()


class TensorBoardTracker(Tracker):
    kind = "tensorboard"

    def __init__(self, out: Path, job: str):
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError as exc:
            raise MissingDependencyError(
                "tensorboard", install='pip install "panovln[tensorboard]"', purpose=f"{job}.tracker=tensorboard"
            ) from exc
        self.dir = out / TB_DIR
        self.writer = SummaryWriter(str(self.dir))
        self.run_id = str(self.dir)
        self._closed = False

    def log(self, values: Mapping[str, Any], step: int) -> None:
        for k, v in _scalars(values).items():
            self.writer.add_scalar(k, v, step)

    def summary(self, values: Mapping[str, Any]) -> None:
        s = _scalars(values)
        for k, v in s.items():
            self.writer.add_scalar(f"summary/{k}", v, 0)
        self.writer.add_text("summary", "\n".join(f"{k}: {v:g}" for k, v in s.items()), 0)

    def finish(self) -> None:
        if not self._closed:
            self.writer.close()
            self._closed = True

    def record(self) -> dict[str, Any]:
        return {"tracker": self.kind, "run_id": self.run_id, "dir": str(self.dir)}


class WandbTracker(Tracker):
    kind = "wandb"

    def __init__(self, out: Path, job: str, project: str, config: Mapping[str, Any] | None, resume_id: str | None):
        try:
            import wandb
        except ImportError as exc:
            raise MissingDependencyError(
                "wandb", install='pip install "panovln[wandb]"', purpose=f"{job}.tracker=wandb"
            ) from exc
        kw: dict[str, Any] = {
            "project": os.environ.get("WANDB_PROJECT") or project,
            "name": out.resolve().name,
            "job_type": job,
            "config": dict(config or {}),
            "dir": os.environ.get("WANDB_DIR") or str(out),
        }
        if resume_id:
            kw.update(id=resume_id, resume="allow")
        self.run = wandb.init(**kw)
        self.run_id = str(self.run.id)
        self.project = kw["project"]
        self._closed = False

    def log(self, values: Mapping[str, Any], step: int) -> None:
        self.run.log(_scalars(values), step=int(step))

    def summary(self, values: Mapping[str, Any]) -> None:
        for k, v in _scalars(values).items():
            self.run.summary[k] = v

    def finish(self) -> None:
        if not self._closed:
            self.run.finish()
            self._closed = True

    def record(self) -> dict[str, Any]:
        url = getattr(self.run, "url", None)
        return {"tracker": self.kind, "run_id": self.run_id, "project": self.project,
                "dir": str(getattr(self.run, "dir", "")), "url": url or None,
                "mode": os.environ.get("WANDB_MODE", "online")}


def require_tracker(kind: str, job: str) -> None:
    """Fail early (before data or models are prepared) when the chosen tracker's extra is absent."""
    import importlib

    module = {"tensorboard": "tensorboard", "wandb": "wandb"}.get(kind)
    if module is None:
        return
    try:
        importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependencyError(
            module, install=f'pip install "panovln[{kind}]"', purpose=f"{job}.tracker={kind}"
        ) from exc


def train_tracker_kind(train_cfg: Any) -> str:
    """``train.tracker``, with the older ``train.tensorboard=true`` meaning ``tensorboard``."""
    kind = getattr(train_cfg, "tracker", "none")
    return "tensorboard" if kind == "none" and getattr(train_cfg, "tensorboard", False) else kind


def open_tracker(kind: str, out: str | Path, *, job: str, project: str = "panovln",
                 config: Mapping[str, Any] | None = None) -> Tracker:
    """Start the tracker ``kind`` for the run directory ``out`` and record it in ``out/tracker.json``."""
    if kind not in TRACKERS:
        raise ConfigError(f"unknown tracker '{kind}'", where=f"{job}.tracker", fix=f"use one of: {', '.join(TRACKERS)}")
    if kind == "none":
        return Tracker()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rec_path = out / TRACKER_FILE
    prev = read_json(rec_path) if rec_path.is_file() else {}
    if kind == "tensorboard":
        tracker: Tracker = TensorBoardTracker(out, job)
    else:
        resume_id = prev.get("run_id") if isinstance(prev, dict) and prev.get("tracker") == "wandb" else None
        tracker = WandbTracker(out, job, project, config, resume_id)
    atomic_write_json(rec_path, tracker.record())
    log.info("%s tracking: %s", kind, tracker.run_id)
    return tracker

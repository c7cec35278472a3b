"""Reading eval run directories (DESIGN §4.2) for replay, with version and field checks.

A run is ``RUN/config.resolved.yaml`` + ``RUN/meta.json`` + ``RUN/episodes.jsonl`` (+ ``summary.json``).
Every problem a user can fix (missing file, incompatible version, missing field) is a
:class:`DataError` naming the file and the field.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..errors import DataError
from ..io import read_json, read_jsonl

REQUIRED_FIELDS = (
    "episode_id",
    "scene_id",
    "instruction",
    "positions",
    "geodesic_to_goal",
    "reference_locations",
    "actions",
    "stop_called",
    "plans",
)
METRIC_FIELDS = ("ne", "os", "success", "spl", "ndtw", "sdtw", "path_length", "steps", "calls")
PLAN_FIELDS = ("step", "actions", "uncertainty", "executed")


def _major(version: str) -> str:
    return str(version).split(".")[0]


@dataclass
class EpisodeRecord:
    """One finished episode of an eval run, as the replay needs it."""

    episode_id: str
    scene_id: str
    instruction: str
    positions: np.ndarray  # (N, 3)
    geodesic_to_goal: np.ndarray  # (N,)
    reference_locations: np.ndarray  # (M, 3)
    actions: list[int]
    stop_called: bool
    plans: list[dict]
    metrics: dict[str, Any]
    raw: dict[str, Any] = field(repr=False, default_factory=dict)

    @property
    def goal_position(self) -> np.ndarray | None:
        """The goal: the record's ``goal_position`` / ``goals`` if present, else the reference end."""
        for key in ("goal_position", "goal"):
            if key in self.raw:
                return np.asarray(self.raw[key], dtype=np.float64)
        goals = self.raw.get("goals")
        if goals:
            g = goals[0]
            return np.asarray(g["position"] if isinstance(g, dict) else g, dtype=np.float64)
        if len(self.reference_locations):
            return self.reference_locations[-1]
        return None

    def plan_at(self, index: int) -> tuple[int, dict] | None:
        """The policy call that planned the action taken from position ``index``: (call k, plan)."""
        best = None
        for k, p in enumerate(self.plans):
            if int(p["step"]) <= index:
                best = (k, p)
            else:
                break
        return best


def _parse_record(obj: dict, where: str) -> EpisodeRecord:
    missing = [f for f in REQUIRED_FIELDS if f not in obj]
    if missing:
        raise DataError(
            f"episode record lacks required field(s): {', '.join(missing)}",
            where=where,
            fix="this record is not from a compatible 'panovln eval' (DESIGN §4.2); re-run the eval "
            "with this panovln version",
        )
    try:
        pos = np.asarray(obj["positions"], dtype=np.float64).reshape(-1, 3)
        geo = np.asarray(obj["geodesic_to_goal"], dtype=np.float64).reshape(-1)
        ref = np.asarray(obj["reference_locations"], dtype=np.float64).reshape(-1, 3)
    except (TypeError, ValueError) as exc:
        raise DataError(
            f"episode record has malformed positions/geodesic_to_goal/reference_locations: {exc}",
            where=where,
            fix="positions and reference_locations are lists of [x, y, z]",
        ) from exc
    if len(pos) == 0:
        raise DataError(
            "episode record has no positions",
            where=f"{where}: positions",
            fix="positions holds the pose after reset and after every action",
        )
    if len(geo) != len(pos):
        raise DataError(
            f"geodesic_to_goal has {len(geo)} values for {len(pos)} positions",
            where=where,
            fix="the two lists must have the same length (DESIGN §4.2)",
        )
    plans = list(obj["plans"] or [])
    for k, p in enumerate(plans):
        lack = [f for f in PLAN_FIELDS if f not in p]
        if lack:
            raise DataError(
                f"plans[{k}] lacks {', '.join(lack)}",
                where=where,
                fix="each plan is {step, actions, uncertainty, executed, latency_s} (DESIGN §4.2)",
            )
    metrics = {k: obj[k] for k in METRIC_FIELDS if k in obj}
    return EpisodeRecord(
        str(obj["episode_id"]),
        str(obj["scene_id"]),
        str(obj["instruction"]),
        pos,
        geo,
        ref,
        [int(a) for a in obj["actions"]],
        bool(obj["stop_called"]),
        plans,
        metrics,
        obj,
    )


class RunDir:
    """An eval run directory opened for replay (meta version checked on open)."""

    def __init__(self, path: str | Path, *, require_episodes: bool = True):
        self.path = Path(path)
        if not self.path.is_dir():
            raise DataError(
                f"run directory not found: {self.path}",
                where=str(self.path),
                fix="pass the --out directory of a 'panovln eval' run",
            )
        self.meta = self._read_meta()
        self.episodes_path = self.path / "episodes.jsonl"
        if require_episodes and not self.record_files():
            raise DataError(
                "the run has no episodes.jsonl",
                where=str(self.episodes_path),
                fix="pass the --out directory of a 'panovln eval' run that finished at least one episode",
            )
        self._config: Any = None
        self._config_raw: dict | None = None

    def _required_file(self, name: str, fix: str) -> Path:
        p = self.path / name
        if not p.is_file():
            raise DataError(f"the run has no {name}", where=str(p), fix=fix)
        return p

    def _read_meta(self) -> dict:
        p = self._required_file("meta.json", "pass the --out directory of a 'panovln eval' run (it writes meta.json)")
        meta = read_json(p)
        version = meta.get("version") if isinstance(meta, dict) else None
        if version is None:
            raise DataError(
                "meta.json has no 'version'", where=str(p), fix="re-run the eval with this panovln"
            )
        if _major(version) != _major(__version__):
            raise DataError(
                f"the run was written by panovln {version}, incompatible with {__version__} "
                "(major version differs)",
                where=str(p),
                fix=f"replay it with panovln {_major(version)}.x, or re-run the eval",
            )
        return meta

    # ------------------------------------------------------------ config
    def _config_path(self) -> Path:
        return self._required_file("config.resolved.yaml", "pass the --out directory of a 'panovln eval' run")

    @property
    def config_raw(self) -> dict:
        """``config.resolved.yaml`` as a plain dict (no validation)."""
        if self._config_raw is None:
            import yaml

            p = self._config_path()
            try:
                self._config_raw = yaml.safe_load(p.read_text()) or {}
            except yaml.YAMLError as exc:
                raise DataError(f"config.resolved.yaml is not valid YAML: {exc}", where=str(p)) from exc
        return self._config_raw

    @property
    def config(self):
        """The validated :class:`PanovlnConfig` of the run."""
        if self._config is None:
            from ..config import load_config
            from ..errors import ConfigError

            p = self._config_path()
            try:
                self._config = load_config(str(p), []).config
            except ConfigError as exc:
                raise DataError(
                    f"the run's config does not validate with this panovln: {exc.what}",
                    where=str(p),
                    fix="re-run the eval with this panovln version",
                ) from exc
        return self._config

    def cfg_value(self, dotted: str, default: Any = None) -> Any:
        node: Any = self.config_raw
        for part in dotted.split("."):
            if not isinstance(node, dict) or part not in node:
                return default
            node = node[part]
        return node

    def summary(self) -> dict:
        p = self.path / "summary.json"
        if not p.is_file():
            raise DataError(
                "the run has no summary.json",
                where=str(p),
                fix="let the eval finish (it writes summary.json), or run 'panovln metrics' on it",
            )
        s = read_json(p)
        if not isinstance(s, dict):
            raise DataError("summary.json is not a JSON object", where=str(p))
        return s

    # ------------------------------------------------------------ episodes
    def record_files(self) -> list[Path]:
        """``episodes.jsonl`` plus the per-rank files of a distributed run still in progress."""
        files = [self.episodes_path] if self.episodes_path.is_file() else []
        return files + sorted(self.path.glob("episodes.rank-*.jsonl"))

    def _iter_located(self) -> Iterator[tuple[dict, str]]:
        seen: set[str] = set()
        for f in self.record_files():
            for i, obj in enumerate(read_jsonl(f)):
                eid = str(obj.get("episode_id")) if isinstance(obj, dict) else None
                if eid is None or eid in seen:  # first record of an id wins (as 'panovln metrics')
                    continue
                seen.add(eid)
                yield obj, f"{f}: line {i + 1}"

    def iter_records(self) -> Iterator[EpisodeRecord]:
        for obj, where in self._iter_located():
            yield _parse_record(obj, where)

    def iter_raw(self) -> Iterator[dict]:
        for obj, _ in self._iter_located():
            yield obj

    def episode(self, episode_id: str | int) -> EpisodeRecord:
        want = str(episode_id)
        seen = []
        for obj, where in self._iter_located():
            eid = str(obj.get("episode_id"))
            if eid == want:
                return _parse_record(obj, where)
            seen.append(eid)
        shown = ", ".join(seen[:10]) + (" …" if len(seen) > 10 else "")
        raise DataError(
            f"episode '{want}' is not in this run",
            where=str(self.episodes_path),
            fix=f"choose one of: {shown or '(no episodes recorded)'}",
        )

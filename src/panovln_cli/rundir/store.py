"""Reading and merging the records of a run directory, and :class:`RunDir`, a run opened for replay.

Readers take the union of ``episodes.jsonl`` and every ``episodes.rank-R.jsonl``, keyed by
``episode_id`` (first record wins), so a run can be killed at any moment and resumed with any
number of ranks. Every problem a user can fix (missing file, incompatible version, missing field)
is a :class:`DataError` naming the file and the field.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from .. import __version__
from ..errors import DataError
from ..fileio import atomic_write_bytes, dumps, read_json, read_jsonl
from .layout import CONFIG_FILE, EPISODES_FILE, META_FILE, RANK_GLOB, SUMMARY_FILE, record_files
from .records import EpisodeRecord, parse_record, validate_record


def record_lines(run_dir: str | Path) -> Iterator[tuple[Any, str]]:
    """Every line of every record file, with where it is (``FILE: line N``), duplicates included."""
    for path in record_files(run_dir):
        for i, obj in enumerate(read_jsonl(path), 1):
            yield obj, f"{path}: line {i}"


def read_records(run_dir: str | Path, *, validate: bool = True) -> dict[str, dict]:
    """All finished episodes of a run directory, by episode id (union of all record files)."""
    out: dict[str, dict] = {}
    for rec, where in record_lines(run_dir):
        if validate:
            rec = validate_record(rec, where)
        out.setdefault(str(rec["episode_id"]), rec)
    return out


def ordered(records: dict[str, dict], order: Iterable[str] | None = None) -> list[dict]:
    """Records in episode order (``order`` = ids of the episode list); others follow in file order."""
    if order is None:
        return list(records.values())
    order = list(order)
    seen = set(order)
    return [records[i] for i in order if i in records] + [r for k, r in records.items() if k not in seen]


def write_merged(run_dir: str | Path, records: Sequence[dict]) -> Path:
    """Rewrite ``episodes.jsonl`` atomically with ``records`` (already ordered)."""
    data = "".join(dumps(r) + "\n" for r in records).encode("utf-8")
    return atomic_write_bytes(Path(run_dir) / EPISODES_FILE, data)


def remove_rank_files(run_dir: str | Path) -> None:
    for p in Path(run_dir).glob(RANK_GLOB):
        try:
            p.unlink()
        except FileNotFoundError:  # another rank merged at the same moment
            pass


def _major(version: str) -> str:
    return str(version).split(".")[0]


class RunDir:
    """An eval run directory opened for replay (meta version checked on open)."""

    def __init__(self, path: str | Path, *, require_episodes: bool = True):
        self.path = Path(path)
        if not self.path.is_dir():
            raise DataError(f"run directory not found: {self.path}", where=str(self.path),
                            fix="pass the --out directory of a 'panovln eval' run")
        self.meta = self._read_meta()
        self.episodes_path = self.path / EPISODES_FILE
        if require_episodes and not self.record_files():
            raise DataError(
                "the run has no episodes.jsonl", where=str(self.episodes_path),
                fix="pass the --out directory of a 'panovln eval' run that finished at least one episode")
        self._config: Any = None
        self._config_raw: dict | None = None

    def _required_file(self, name: str, fix: str) -> Path:
        p = self.path / name
        if not p.is_file():
            raise DataError(f"the run has no {name}", where=str(p), fix=fix)
        return p

    def _read_meta(self) -> dict:
        p = self._required_file(META_FILE, "pass the --out directory of a 'panovln eval' run (it writes meta.json)")
        meta = read_json(p)
        version = meta.get("version") if isinstance(meta, dict) else None
        if version is None:
            raise DataError("meta.json has no 'version'", where=str(p), fix="re-run the eval with this panovln")
        if _major(version) != _major(__version__):
            raise DataError(
                f"the run was written by panovln {version}, incompatible with {__version__} "
                "(major version differs)",
                where=str(p), fix=f"replay it with panovln {_major(version)}.x, or re-run the eval")
        return meta

    # ------------------------------------------------------------ config
    def _config_path(self) -> Path:
        return self._required_file(CONFIG_FILE, "pass the --out directory of a 'panovln eval' run")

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
                raise DataError(f"the run's config does not validate with this panovln: {exc.what}",
                                where=str(p), fix="re-run the eval with this panovln version") from exc
        return self._config

    def cfg_value(self, dotted: str, default: Any = None) -> Any:
        node: Any = self.config_raw
        for part in dotted.split("."):
            if not isinstance(node, dict) or part not in node:
                return default
            node = node[part]
        return node

    def summary(self) -> dict:
        p = self.path / SUMMARY_FILE
        if not p.is_file():
            raise DataError("the run has no summary.json", where=str(p),
                            fix="let the eval finish (it writes summary.json), or run 'panovln metrics' on it")
        s = read_json(p)
        if not isinstance(s, dict):
            raise DataError("summary.json is not a JSON object", where=str(p))
        return s

    # ------------------------------------------------------------ episodes
    def record_files(self) -> list[Path]:
        """``episodes.jsonl`` plus the per-rank files of a distributed run still in progress."""
        return record_files(self.path)

    def _iter_located(self) -> Iterator[tuple[dict, str]]:
        seen: set[str] = set()
        for obj, where in record_lines(self.path):
            eid = str(obj.get("episode_id")) if isinstance(obj, dict) else None
            if eid is None or eid in seen:  # first record of an id wins (as 'panovln metrics')
                continue
            seen.add(eid)
            yield obj, where

    def iter_records(self) -> Iterator[EpisodeRecord]:
        for obj, where in self._iter_located():
            yield parse_record(obj, where)

    def iter_raw(self) -> Iterator[dict]:
        for obj, _ in self._iter_located():
            yield obj

    def episode(self, episode_id: str | int) -> EpisodeRecord:
        want = str(episode_id)
        seen = []
        for obj, where in self._iter_located():
            eid = str(obj.get("episode_id"))
            if eid == want:
                return parse_record(obj, where)
            seen.append(eid)
        shown = ", ".join(seen[:10]) + (" …" if len(seen) > 10 else "")
        raise DataError(f"episode '{want}' is not in this run", where=str(self.episodes_path),
                        fix=f"choose one of: {shown or '(no episodes recorded)'}")

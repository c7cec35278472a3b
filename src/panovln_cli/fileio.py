"""Atomic file writes and append-only JSONL logs (DESIGN §3)."""

from __future__ import annotations

import gzip
import json
import math
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from .errors import DataError


def _json_default(obj: Any) -> Any:
    try:
        import numpy as np

        if isinstance(obj, np.generic):
            return obj.item()
        if isinstance(obj, np.ndarray):
            return obj.tolist()
    except ImportError:  # pragma: no cover
        pass
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def dumps(obj: Any, **kw: Any) -> str:
    """json.dumps that keeps ``Infinity`` for non-finite distances and accepts numpy scalars."""
    return json.dumps(obj, default=_json_default, allow_nan=True, **kw)


_UMASK: int | None = None


def _umask() -> int:
    """The process umask (read once; ``os.umask`` can only be read by setting it)."""
    global _UMASK
    if _UMASK is None:
        try:  # Linux: readable without changing it (no race with other threads)
            with open("/proc/self/status", encoding="ascii") as f:
                _UMASK = next(int(ln.split()[1], 8) for ln in f if ln.startswith("Umask:"))
        except (OSError, StopIteration, ValueError, IndexError):
            _UMASK = os.umask(0o022)
            os.umask(_UMASK)
    return _UMASK


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` via a temp file in the same folder + ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            # mkstemp creates 0600: give the file the mode a plain open() would (shared run dirs)
            os.fchmod(f.fileno(), 0o666 & ~_umask())
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj: Any, *, indent: int | None = 2) -> Path:
    path = Path(path)
    text = dumps(obj, indent=indent) + "\n"
    if path.suffix == ".gz":
        return atomic_write_bytes(path, gzip.compress(text.encode("utf-8"), mtime=0))
    return atomic_write_text(path, text)


def _missing_fix(path: Path) -> str:
    where = f" (relative to {Path.cwd()})" if not path.is_absolute() else ""
    return f"check the path{where}; it must name an existing file"


def read_json(path: str | os.PathLike) -> Any:
    """Read ``.json`` or ``.json.gz``; a missing or malformed file is a :class:`DataError`."""
    path = Path(path)
    if not path.exists():
        raise DataError(f"file not found: {path}", where=str(path), fix=_missing_fix(path))
    try:
        if path.suffix == ".gz":
            with gzip.open(path, "rt", encoding="utf-8") as f:
                return json.load(f)
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (json.JSONDecodeError, OSError, EOFError, UnicodeDecodeError) as exc:
        raise DataError(f"cannot parse JSON: {exc}", where=str(path),
                        fix="the file is corrupt or truncated; regenerate it") from exc


class JsonlAppender:
    """Append-only JSONL log; every record is written and flushed (and fsynced) on its own."""

    def __init__(self, path: str | os.PathLike, *, fsync: bool = True):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fsync = fsync
        # repair a torn last line left by a killed writer, so appends stay parseable
        if self.path.exists() and self.path.stat().st_size > 0:
            with open(self.path, "rb") as f:
                f.seek(-1, os.SEEK_END)
                last = f.read(1)
            if last != b"\n":
                _truncate_torn_tail(self.path)
        self._f = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - held open across writes, closed by close()

    def write(self, record: dict) -> None:
        self._f.write(dumps(record) + "\n")
        self._f.flush()
        if self._fsync:
            os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> JsonlAppender:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _truncate_torn_tail(path: Path) -> None:
    data = path.read_bytes()
    cut = data.rfind(b"\n") + 1
    with open(path, "r+b") as f:
        f.truncate(cut)


def read_jsonl(path: str | os.PathLike, *, tolerate_torn_tail: bool = True) -> Iterator[dict]:
    """Yield records; a torn (unterminated) last line from a killed writer is ignored."""
    path = Path(path)
    if not path.exists():
        raise DataError(f"file not found: {path}", where=str(path), fix=_missing_fix(path))
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            yield json.loads(line)
        except json.JSONDecodeError as exc:
            if tolerate_torn_tail and i == len(lines):
                return
            raise DataError(f"malformed JSON on line {i}: {exc.msg}", where=f"{path}:{i}",
                            fix="remove or repair that line") from exc


def finite_or_inf(x: float) -> float:
    """Normalise NaN to +inf for distances (a NaN distance means 'unreachable')."""
    return float("inf") if (x is None or math.isnan(x)) else float(x)


def iter_chunks(seq: list, n: int) -> Iterable[list]:
    for i in range(0, len(seq), n):
        yield seq[i : i + n]

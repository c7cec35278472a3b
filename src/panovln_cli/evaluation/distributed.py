"""Ranks and local worker processes.

* ``detect_world()``: (rank, world size, launcher) from :func:`panovln_cli.distributed.world`
  (torchrun, else SLURM, else a single process).
* ``spawn_workers()``: ``--workers N`` runs N local processes (``python -m
  panovln_cli.evaluation.worker``), each a rank of a local world writing its own
  ``episodes.rank-R.jsonl``; the parent follows their files for progress and merges at the end.
* ``RecordTail``: reads the complete new lines appended to record files since the last poll.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from .. import errors as _errors
from ..distributed import WORLD_VARS, world
from ..errors import PanovlnError, SimulatorError
from ..rundir import record_files

ERROR_FILE = ".rank-{rank}.error.json"


def detect_world(environ: dict | None = None) -> tuple[int, int, str]:
    """(rank, world size, launcher): :func:`panovln_cli.distributed.world` as a tuple."""
    w = world(environ)
    return w.rank, w.size, w.launcher


class RecordTail:
    """Follows record files (``episodes*.jsonl`` of a run) and returns newly completed records."""

    def __init__(self, run_dir: str | Path, skip_existing: bool = True):
        self.run_dir = Path(run_dir)
        self._pos: dict[Path, int] = {}
        if skip_existing:
            for p in record_files(self.run_dir):
                self._pos[p] = p.stat().st_size

    def poll(self) -> list[dict]:
        out = []
        for p in record_files(self.run_dir):
            start = self._pos.get(p, 0)
            try:
                size = p.stat().st_size
                if size <= start:
                    continue
                with open(p, "rb") as f:
                    f.seek(start)
                    chunk = f.read(size - start)
            except FileNotFoundError:
                continue
            cut = chunk.rfind(b"\n") + 1
            self._pos[p] = start + cut
            for line in chunk[:cut].decode("utf-8").splitlines():
                if line.strip():
                    try:
                        out.append(json.loads(line))
                    except json.JSONDecodeError:
                        pass
        return out


def write_worker_error(run_dir: str | Path, rank: int, exc: BaseException) -> None:
    info = {"kind": type(exc).__name__, "what": getattr(exc, "what", str(exc)),
            "where": getattr(exc, "where", None), "fix": getattr(exc, "fix", None)}
    (Path(run_dir) / ERROR_FILE.format(rank=rank)).write_text(json.dumps(info))


def clear_worker_errors(run_dir: str | Path) -> int:
    """Remove the ranks' error files (stale ones from a killed run, or the other ranks' after the first
    failure was reported); returns how many were removed."""
    n = 0
    for path in Path(run_dir).glob(ERROR_FILE.format(rank="*")):
        try:
            path.unlink()
            n += 1
        except OSError:
            pass
    return n


def _worker_error(run_dir: Path, rank: int, code: int) -> PanovlnError:
    path = run_dir / ERROR_FILE.format(rank=rank)
    try:
        info = json.loads(path.read_text())
        path.unlink()
    except (OSError, json.JSONDecodeError):
        return SimulatorError(f"eval worker {rank} exited with status {code}",
                              fix="re-run with --workers 1 (or --debug) to see the failure; finished "
                                  "episodes are kept and skipped on re-run")
    cls = getattr(_errors, info.get("kind", ""), None)
    what = f"eval worker {rank}: {info.get('what')}"
    if isinstance(cls, type) and issubclass(cls, PanovlnError) and cls is not _errors.MissingDependencyError:
        return cls(what, where=info.get("where"), fix=info.get("fix"))
    err = SimulatorError(what, where=info.get("where"), fix=info.get("fix"))
    if info.get("kind") in ("ConfigError", "DataError", "MissingDependencyError"):
        err.exit_code = 2
    return err


def spawn_workers(run_dir: str | Path, n: int, *, overrides: Sequence[str] = (),
                  on_records: Callable[[list[dict]], None] | None = None, poll_s: float = 0.25) -> None:
    """Run ``n`` local worker processes over the run's config; raise if one fails."""
    run_dir = Path(run_dir)
    cores = os.cpu_count() or 1
    per = max(1, cores // n)
    tail = RecordTail(run_dir)
    procs: list[subprocess.Popen] = []
    env = dict(os.environ)
    for k in WORLD_VARS:
        env.pop(k, None)
    env.setdefault("OMP_NUM_THREADS", str(per))
    extra = list(overrides)
    if not any(o.startswith("sim.threads=") for o in extra):
        extra.append(f"sim.threads={per}")
    clear_worker_errors(run_dir)  # a killed earlier run's files must not be read as this run's
    try:
        for rank in range(n):
            cmd = [sys.executable, "-m", "panovln_cli.evaluation.worker", str(run_dir), str(rank), str(n), *extra]
            procs.append(subprocess.Popen(cmd, env=env))
        while True:
            codes = [p.poll() for p in procs]
            new = tail.poll()
            if new and on_records is not None:
                on_records(new)
            if any(c not in (None, 0) for c in codes):
                bad = next(i for i, c in enumerate(codes) if c not in (None, 0))
                for p in procs:
                    if p.poll() is None:
                        p.terminate()
                for p in procs:
                    p.wait()
                raise _worker_error(run_dir, bad, codes[bad])
            if all(c == 0 for c in codes):
                new = tail.poll()
                if new and on_records is not None:
                    on_records(new)
                return
            time.sleep(poll_s)
    except BaseException:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        raise
    finally:
        clear_worker_errors(run_dir)

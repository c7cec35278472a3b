"""Shared by the pool tests: start a script whose pool workers record their pids, SIGKILL the script,
and check that the workers end within seconds (parent_watch)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from panovln_cli.parent_watch import PARENT_POLL_S

HOLD_TASK = """
import os, sys, time
from pathlib import Path

def hold(out):
    Path(out, str(os.getpid())).write_text("")
    time.sleep(120)
"""  # the pool task of assert_workers_die_with_parent's scripts


def running(pid: int) -> bool:
    """A process that exists and is not a zombie (an orphan's zombie may wait for a reaper)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (FileNotFoundError, ProcessLookupError):
        return False
    return fields[0] != "Z"


def assert_workers_die_with_parent(script_text: str, tmp_path: Path, n_workers: int = 2) -> None:
    """``script_text`` runs a pool of ``n_workers`` whose task writes ``OUT/<pid>`` and sleeps (OUT = argv[1])."""
    script = tmp_path / "pool.py"
    script.write_text(script_text)
    out = tmp_path / "pids"
    out.mkdir()
    proc = subprocess.Popen([sys.executable, str(script), str(out)])
    try:
        deadline = time.time() + 120
        while len(list(out.iterdir())) < n_workers and time.time() < deadline and proc.poll() is None:
            time.sleep(0.2)
        pids = [int(p.name) for p in out.iterdir()]
        assert len(pids) == n_workers, f"the workers did not start (pool exited with {proc.poll()})"
        time.sleep(2 * PARENT_POLL_S)
        assert all(running(p) for p in pids), "workers must keep working while their parent lives"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        deadline = time.time() + 10 * PARENT_POLL_S + 5
        while any(running(p) for p in pids) and time.time() < deadline:
            time.sleep(0.2)
        assert not any(running(p) for p in pids), "pool workers outlived their killed parent"
    finally:
        if proc.poll() is None:
            proc.kill()
        for p in out.iterdir():
            try:
                os.kill(int(p.name), signal.SIGKILL)
            except ProcessLookupError:
                pass

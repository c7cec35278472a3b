"""parent_watch: a spawn pool's workers (build-data, synthetic benchmark, training prep) end when the
process that started them is killed, instead of working on for minutes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from panovln_cli.parent_watch import PARENT_POLL_S

POOL_SCRIPT = '''
import multiprocessing as mp, os, sys, time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from panovln_cli.parent_watch import exit_with_parent

def hold(out):
    Path(out, str(os.getpid())).write_text("")
    time.sleep(120)

if __name__ == "__main__":
    out = sys.argv[1]
    # the pools of datagen/dataset.py and bench/synthetic.py, as they are built
    with ProcessPoolExecutor(2, mp_context=mp.get_context("spawn"), initializer=exit_with_parent,
                             initargs=(os.getpid(),)) as pool:
        list(pool.map(hold, [out, out]))
'''


def _running(pid: int) -> bool:
    """A process that exists and is not a zombie (an orphan's zombie may wait for a reaper)."""
    from pathlib import Path

    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (FileNotFoundError, ProcessLookupError):
        return False
    return fields[0] != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_pool_workers_exit_when_their_parent_is_killed(tmp_path):
    script = tmp_path / "pool.py"
    script.write_text(POOL_SCRIPT)
    out = tmp_path / "pids"
    out.mkdir()
    proc = subprocess.Popen([sys.executable, str(script), str(out)])
    try:
        deadline = time.time() + 120
        while len(list(out.iterdir())) < 2 and time.time() < deadline and proc.poll() is None:
            time.sleep(0.2)
        pids = [int(p.name) for p in out.iterdir()]
        assert len(pids) == 2, f"the workers did not start (pool exited with {proc.poll()})"
        assert all(_running(p) for p in pids)
        time.sleep(2 * PARENT_POLL_S)
        assert all(_running(p) for p in pids), "workers must keep working while their parent lives"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        deadline = time.time() + 10 * PARENT_POLL_S + 5
        while any(_running(p) for p in pids) and time.time() < deadline:
            time.sleep(0.2)
        assert not any(_running(p) for p in pids), "pool workers outlived their killed parent"
    finally:
        if proc.poll() is None:
            proc.kill()
        for p in out.iterdir():
            try:
                os.kill(int(p.name), signal.SIGKILL)
            except ProcessLookupError:
                pass


class _Recorded(Exception):
    pass


def test_build_data_and_benchmark_pools_install_the_watch(tmp_path, monkeypatch):
    """Both spawn pools outside training start their workers with the watch on this process."""
    import concurrent.futures

    from panovln_cli.bench.synthetic import build_synthetic_benchmark
    from panovln_cli.config import load_config
    from panovln_cli.datagen.dataset import build_dataset
    from panovln_cli.parent_watch import exit_with_parent

    seen = []

    def recording_pool(*args, **kwargs):  # stops the build before any work
        seen.append(kwargs)
        raise _Recorded

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", recording_pool)
    bench = load_config("smoke/synthetic-bench-tiny", ["bench.build_workers=2", f"bench.synthetic_dir={tmp_path / 'b'}"])
    with pytest.raises(_Recorded):
        build_synthetic_benchmark(bench.config, tmp_path / "b")
    data = load_config("base/cpu", ["data.scenes=2", "data.workers=2", "data.routes_per_scene=1"])
    with pytest.raises(_Recorded):
        build_dataset(data.config, tmp_path / "d")
    assert len(seen) == 2
    for kw in seen:
        assert kw["initializer"] is exit_with_parent and kw["initargs"] == (os.getpid(),)

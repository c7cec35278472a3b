"""parent_watch: a spawn pool's workers (build-data, synthetic benchmark, training prep) end when the
process that started them is killed, instead of working on for minutes."""

from __future__ import annotations

import os
import sys

import pytest

from pool_helpers import HOLD_TASK, assert_workers_die_with_parent

POOL_SCRIPT = HOLD_TASK + '''
import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor

from panovln_cli.parent_watch import exit_with_parent

if __name__ == "__main__":
    out = sys.argv[1]
    # the pools of datagen/dataset.py and bench/synthetic.py, as they are built
    with ProcessPoolExecutor(2, mp_context=mp.get_context("spawn"), initializer=exit_with_parent,
                             initargs=(os.getpid(),)) as pool:
        list(pool.map(hold, [out, out]))
'''


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_pool_workers_exit_when_their_parent_is_killed(tmp_path):
    assert_workers_die_with_parent(POOL_SCRIPT, tmp_path)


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

"""Rank error files of ``panovln eval --workers N`` never outlive the run that wrote them (issue 16, item 8)."""

from __future__ import annotations

import json

import pytest

from panovln_cli.errors import DataError
from panovln_cli.evaluation import distributed as dist


class _FakePopen:
    """Stands in for subprocess.Popen: rank ``fail`` writes its error file and exits 1, others exit 0
    (a terminated rank also leaves an error file, as a real worker's error boundary does)."""

    fail: int | None = None

    def __init__(self, cmd, env=None):
        self.run_dir, self.rank = cmd[3], int(cmd[4])
        self.code = None

    def poll(self):
        if self.code is None:
            if self.rank == self.fail:
                dist.write_worker_error(self.run_dir, self.rank, DataError("bad episode file", where="x.json"))
                self.code = 1
            else:
                self.code = 0
        return self.code

    def terminate(self):
        dist.write_worker_error(self.run_dir, self.rank, KeyboardInterrupt())
        self.code = -15

    def wait(self, timeout=None):
        return self.code


@pytest.fixture
def fake_popen(monkeypatch):
    monkeypatch.setattr(dist.subprocess, "Popen", _FakePopen)
    yield _FakePopen
    _FakePopen.fail = None


def test_a_stale_error_file_from_a_killed_run_is_removed_and_not_reported(tmp_path, fake_popen):
    (tmp_path / ".rank-1.error.json").write_text(json.dumps({"kind": "DataError", "what": "old run"}))
    dist.spawn_workers(tmp_path, 2, poll_s=0.0)
    assert not list(tmp_path.glob(".rank-*.error.json"))


def test_a_failed_rank_is_reported_and_no_error_file_is_left_behind(tmp_path, fake_popen):
    fake_popen.fail = 0
    with pytest.raises(DataError, match="eval worker 0: bad episode file"):
        dist.spawn_workers(tmp_path, 3, poll_s=0.0)
    assert not list(tmp_path.glob(".rank-*.error.json"))


def test_clear_worker_errors_counts_what_it_removed(tmp_path):
    for r in (0, 2):
        (tmp_path / f".rank-{r}.error.json").write_text("{}")
    (tmp_path / "episodes.rank-0.jsonl").write_text("")
    assert dist.clear_worker_errors(tmp_path) == 2
    assert [p.name for p in tmp_path.iterdir()] == ["episodes.rank-0.jsonl"]

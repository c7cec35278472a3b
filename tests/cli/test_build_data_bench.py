"""``panovln build-data`` in its synthetic-benchmark mode: preset, flag, summary, exit codes."""

from __future__ import annotations

import json

import pytest

TINY = ["--set", "bench.houses_train=1", "--set", "bench.houses_val_unseen=1", "--set", "bench.houses_val_dev=0", "--set", "bench.episodes_per_house=2",
        "--set", "bench.val_seen_per_house=1", "--set", "bench.min_house_area_m2=30",
        "--set", "bench.max_house_area_m2=45", "--set", "bench.build_workers=1"]


def test_preset_builds_the_benchmark(run_cli, tmp_path, capsys):
    rc = run_cli("build-data", "-c", "smoke/synthetic-bench-tiny", "--set", "bench.episodes_per_house=2",
                 "--set", "bench.build_workers=1", "--out", str(tmp_path / "b"))
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    for split in ("train", "val_seen", "val_unseen"):
        assert (tmp_path / "b" / "episodes" / split / f"{split}.json.gz").exists()
        assert (tmp_path / "b" / "episodes" / split / f"{split}_gt.json.gz").exists()
    man = json.loads((tmp_path / "b" / "manifest.json").read_text())
    assert man["splits"]["val_unseen"]["episodes"] == 2
    assert "val_unseen" in cap.out and "episodes" in cap.out  # the summary table
    assert "houses" in cap.err  # the progress bar


def test_flag_builds_and_second_run_reuses(run_cli, tmp_path, capsys):
    out = str(tmp_path / "c")
    assert run_cli("build-data", "--synthetic-bench", *TINY, "--out", out) == 0
    capsys.readouterr()
    assert run_cli("build-data", "--mode", "synthetic-bench", *TINY, "--out", out) == 0
    assert "0 houses built, 2 reused" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("args", [
    ["--synthetic-bench", "--set", "bench.houses_train=0"],
    ["--synthetic-bench", "--set", "bench.min_geodesic_m=30"],
    ["--synthetic-bench", "--set", "bench.no_such_key=1"],
    ["--synthetic-bench", "--mode", "routes"],
    ["-c", "no/such/preset"],
])
def test_bad_config_exits_2(run_cli, tmp_path, capsys, args):
    assert run_cli("build-data", *args, "--out", str(tmp_path / "x")) == 2
    assert not (tmp_path / "x" / "manifest.json").exists()

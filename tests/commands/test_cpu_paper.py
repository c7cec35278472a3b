"""``commands/cpu_paper.sh``: the CPU-scale paper recipe's plumbing, for real, on a seconds-scale benchmark.

2 episodes per evaluation, 1 update per trained row, a 3-house benchmark built into tmp; every table writes
OUT/TABLE/metrics.{md,json} with its rows next to the paper's, and a second invocation skips every phase.
The eval-only tables run in the default suite; all tables (~20 trainings) are ``slow``.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "commands" / "cpu_paper.sh"
TINY_BENCH = ("bench.houses_train=1 bench.houses_val_unseen=1 bench.houses_val_dev=1 bench.episodes_per_house=4 "
              "bench.val_seen_per_house=0 bench.val_unseen_per_house=null bench.min_house_area_m2=30 "
              "bench.max_house_area_m2=50 bench.min_geodesic_m=2.0 bench.max_geodesic_m=12.0 eval.max_steps=24 "
              "train.per_device_batch=2 train.effective_batch=2")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(tmp_path: Path, **extra: str) -> dict[str, str]:
    bindir = tmp_path / "bin"
    bindir.mkdir(exist_ok=True)
    wrapper = bindir / "panovln"  # this checkout's package, whatever 'panovln' is installed
    wrapper.write_text(f'#!/bin/sh\nexec env PYTHONPATH="{ROOT / "src"}" "{sys.executable}" -m panovln_cli "$@"\n')
    wrapper.chmod(0o755)
    bench = tmp_path / "bench"
    sets = " ".join(f"--set {kv}" for kv in [f"bench.synthetic_dir={bench}", *TINY_BENCH.split()])
    return {**os.environ, "PATH": f"{bindir}{os.pathsep}{os.environ['PATH']}",
            "PYTHONPATH": str(ROOT / "src"), "OMP_NUM_THREADS": "1",
            "OUT": str(tmp_path / "out"), "BENCH_DIR": str(bench), "BENCH_SETS": sets,
            "STEPS": "1", "EPISODES": "2", "WORKERS": "1", **extra}


def _run(env: dict[str, str]) -> str:
    res = subprocess.run(["bash", str(SCRIPT)], env=env, cwd=ROOT, capture_output=True, text=True, timeout=3600)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    return res.stdout


def _stamps(out: Path) -> dict[str, float]:
    files = [*out.rglob("summary.json"), *out.rglob("recipe-trained"), *out.rglob("TRIAL.jsonl")]
    return {str(f): f.stat().st_mtime for f in files}


def _check_table(out: Path, table: str, runs: list[str], paper_rows: list[str] = ()) -> dict:
    md = (out / table / "metrics.md").read_text()
    doc = json.loads((out / table / "metrics.json").read_text())
    names = [Path(r["run"]).name for r in doc["runs"]]
    assert names == runs, (table, names)
    for run in runs:
        assert run in md, (table, run)
        assert json.loads((out / table / run / "summary.json").read_text())["episodes"] == 2
    if paper_rows:
        lines = doc["compare"]["rows"]
        assert {ln["row"] for ln in lines if ln["source"] == "paper"} >= set(paper_rows), table
        assert {ln["row"] for ln in lines if ln["source"] == "ours"} >= set(runs), table
    assert (out / table / "notes.md").read_text().strip()
    return doc


def test_eval_only_tables_and_resume(tmp_path):
    env = _env(tmp_path, ROWS="cge-ablation action-uncertainty", FIXED_KS="1 18")
    first = _run(env)
    out = tmp_path / "out"
    doc = _check_table(out, "cge-ablation", ["cge", "fixed-1", "fixed-18", "random"],
                       ["fixed-1", "fixed-18", "random", "cge"])
    assert len(doc["paired"]) == 3  # CGE minus each other row
    assert (out / "action-uncertainty" / "uncertainty.csv").stat().st_size > 0
    assert "[cpu_paper] evaluate " in first
    before = _stamps(out)
    again = _run(env)
    assert "skip: evaluation" in again and "[cpu_paper] evaluate " not in again
    assert _stamps(out) == before


@pytest.mark.slow
def test_every_table_two_episodes_and_resume(tmp_path):
    env = _env(tmp_path, FIXED_KS="1 18", HORIZONS="1 18", SCALES="2 4", FULL_SCALE="4", DAGGER_STEPS="1",
               DAGGER_EPISODES="2", ROUTE_SCENES="1", ROUTES_PER_SCENE="2", ROBOT_TRIALS="2", PORT=str(_free_port()),
               NETWORK_DELAY_S="0.01", INFERENCE_DELAY_S="0.01", TRAIN_SETS="--set train.recovery_rollouts=0",
               ROBOT_SETS="--set robot.max_calls=2 --set robot.sim_forward_speed=10 --set robot.sim_turn_rate=20")
    first = _run(env)
    out = tmp_path / "out"
    _check_table(out, "cge-ablation", ["cge", "fixed-1", "fixed-18", "random"], ["cge", "random"])
    _check_table(out, "horizon", ["erp-h1", "erp-h18", "perspective-h1", "perspective-h18"])
    assert "56 visual tokens per call" in (out / "horizon" / "notes.md").read_text()
    doc = json.loads((out / "sampling" / "metrics.json").read_text())
    assert [Path(r["run"]).name for r in doc["runs"]] == ["decision", "erp-h18"]  # random = the horizon table's H=18 ERP run
    _check_table(out, "geometry-encoder", ["panovggt", "none", "depth"], ["none", "panovggt"])
    _check_table(out, "data-composition", ["vlnce-dagger-panovln", "vlnce", "vlnce-dagger"],
                 ["vlnce", "vlnce-dagger", "vlnce-dagger-panovln"])
    _check_table(out, "backbone", ["qwen3.5", "qwen3-vl", "qwen2.5-vl"], ["qwen3.5-4b", "qwen3-vl-4b", "qwen2.5-vl-7b"])
    _check_table(out, "data-scale", ["synthetic-2", "synthetic-4"])
    assert (out / "data-scale" / "figure").is_dir()
    rw = json.loads((out / "realworld-efficiency" / "metrics.json").read_text())
    assert set(rw) == {"sync-cge", "async-cge", "sync-fixed-4", "async-fixed-4", "all"}
    assert len(rw["sync-cge"]["trials"]) == 2 and "compare" in rw["sync-cge"]
    assert "not at CPU scale" in first
    before = _stamps(out)
    again = _run(env)
    assert "skip: training" in again and "[cpu_paper] train " not in again
    assert "[cpu_paper] evaluate " not in again and "[cpu_paper] robot trial " not in again
    assert _stamps(out) == before

"""``commands/navigator_levers.sh``: the lever-ablation recipe's plumbing, for real, on a seconds-scale benchmark.

Baseline and one lever (the curriculum), 2 updates each, checkpoints at steps 1 and 2 evaluated on 2 val_dev
episodes; the paired comparison and the behaviour table are written, the baseline's recovery roll-outs are
reused by the lever, and a second invocation skips every phase. The houses lever trains on its own benchmark
(HOUSES houses in HOUSES_DIR) and is evaluated on the shared one.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import yaml

from commands.test_cpu_paper import ROOT, _env, _stamps

SCRIPT = ROOT / "commands" / "navigator_levers.sh"
TINY_TRAIN_SETS = ("--set train.save_every=1 --set policy.history_max_frames=1 --set sim.erp_height=64 "
                   "--set policy.current_erp_size=[128,64] --set policy.history_erp_size=[64,32]")


def _run(env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(SCRIPT)], env=env, cwd=ROOT, capture_output=True, text=True, timeout=1800)


def test_levers_recipe_runs_compares_and_resumes(tmp_path):
    env = _env(tmp_path, LEVERS="baseline curriculum", STEPS="2", SELECT_STEPS="1 2",
               TRAIN_SETS=TINY_TRAIN_SETS)
    env["BENCH_SETS"] += " --set bench.houses_val_dev=1"
    res = _run(env)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    out = Path(env["OUT"])
    for name in ("baseline", "curriculum"):
        assert (out / name / "final").is_dir()
        for st in (1, 2):
            assert (out / name / f"eval-val_dev-{st}" / "summary.json").is_file()
    assert (out / "curriculum" / "recovery.rank0.json").read_bytes() == (out / "baseline" / "recovery.rank0.json").read_bytes()
    paired = (out / "curriculum" / "paired-2" / "metrics.md").read_text()
    assert "A − B" in paired and "curriculum/eval-val_dev-2" in paired and "baseline/eval-val_dev-2" in paired
    behaviour = (out / "behaviour.md").read_text().split("Navigator behaviour", 1)[1]
    assert "stop prec" in behaviour
    assert all(f"{n}/eval-val_dev-{st} " in behaviour for n in ("baseline", "curriculum") for st in (1, 2))
    stamps = _stamps(out)
    again = _run(env)
    assert again.returncode == 0 and "skip: training curriculum" in again.stdout
    assert _stamps(out) == stamps  # nothing trained or evaluated again


def test_unknown_lever_fails_before_any_work(tmp_path):
    env = _env(tmp_path, LEVERS="baseline nonsense")
    res = _run(env)
    assert res.returncode == 2 and "unknown lever 'nonsense'" in res.stderr
    assert not (Path(env["OUT"]) / "baseline").exists()


def test_houses_lever_trains_on_its_own_benchmark_and_evaluates_on_the_shared_val_dev(tmp_path):
    houses_dir = tmp_path / "bench-houses2"
    env = _env(tmp_path, LEVERS="houses", HOUSES="2", HOUSES_DIR=str(houses_dir), STEPS="1", SELECT_STEPS="1",
               TRAIN_SETS=TINY_TRAIN_SETS)
    env["BENCH_SETS"] += " --set bench.houses_val_dev=1"
    res = _run(env)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    run = Path(env["OUT"]) / "houses"
    resolved = (run / "config.resolved.yaml").read_text()
    assert f"synthetic_dir: {houses_dir}" in resolved and "houses_train: 2" in resolved
    assert json.loads((houses_dir / "manifest.json").read_text())["splits"]["train"]["houses"] == 2
    ev = (run / "eval-val_dev-1" / "config.resolved.yaml").read_text()
    assert f"synthetic_dir: {env['BENCH_DIR']}" in ev and "houses_train: 1" in ev  # the baseline's benchmark


def test_goalroom_lever_labels_the_real_houses_and_saves_its_head(tmp_path):
    env = _env(tmp_path, LEVERS="goalroom", STEPS="1", SELECT_STEPS="1", TRAIN_SETS=TINY_TRAIN_SETS)
    env["BENCH_SETS"] += " --set bench.houses_val_dev=1"
    res = _run(env)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    run = Path(env["OUT"]) / "goalroom"
    resolved = (run / "config.resolved.yaml").read_text()
    assert "goal_room_head: true" in resolved and "goal_room_weight: 1.0" in resolved
    assert (run / "final" / "goal_room_head.safetensors").is_file()
    step = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines() if '"step"' in line]
    assert any(r.get("event") == "step" and r["goal_room_bce"] > 0 for r in step)


def test_seed_lever_trains_the_recipe_from_another_initialisation(tmp_path):
    """... and DEV_HOUSES evaluates it on a larger selection split: the same benchmark with more val_dev houses,
    built in DEV_DIR on first use, whose first val_dev house is the default's."""
    dev = tmp_path / "bench-dev2"
    env = _env(tmp_path, LEVERS="seed44", STEPS="1", SELECT_STEPS="1", TRAIN_SETS=TINY_TRAIN_SETS,
               DEV_HOUSES="2", DEV_DIR=str(dev))
    env["BENCH_SETS"] += " --set bench.houses_val_dev=1"
    res = _run(env)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    out = Path(env["OUT"])
    resolved = yaml.safe_load((out / "seed44" / "config.resolved.yaml").read_text())
    assert resolved["policy"]["seed"] == 44 and resolved["seed"] == 42  # the init changes, the data order does not
    assert resolved["bench"]["houses_val_dev"] == 1  # training is not touched by DEV_HOUSES
    ev = yaml.safe_load((out / "seed44" / "eval-val_dev2-1" / "config.resolved.yaml").read_text())["bench"]
    assert (ev["synthetic_dir"], ev["houses_val_dev"]) == (str(dev), 2)
    assert (out / "seed44" / "eval-val_dev2-1" / "summary.json").is_file()
    houses = json.loads((dev / "manifest.json").read_text())["houses"]["val_dev"]
    assert len(houses) == 2
    assert (dev / "scenes" / "synthetic" / f"{houses[0]}.glb").read_bytes() == (
        Path(env["BENCH_DIR"]) / "scenes" / "synthetic" / f"{houses[0]}.glb").read_bytes()
    assert "seed44/eval-val_dev2-1 " in (out / "behaviour-val_dev2.md").read_text()
    assert not list(out.glob(".behaviour.*"))  # the table's private folder is gone
    bad = _run({**env, "DEV_HOUSES": "twelve"})
    assert bad.returncode == 2 and "DEV_HOUSES='twelve'" in bad.stderr


def test_seed_lever_needs_a_number(tmp_path):
    env = _env(tmp_path, LEVERS="seed4x")
    res = _run(env)
    assert res.returncode == 2 and "seedN needs a whole number N" in res.stderr
    assert not (Path(env["OUT"]) / "seed4x").exists()
    res = _run(_env(tmp_path, LEVERS="baseline routes+nonsense"))  # each part of a combination is checked first
    assert res.returncode == 2 and "unknown lever 'nonsense'" in res.stderr
    assert not (Path(env["OUT"]) / "baseline").exists()


def test_routes_lever_mixes_decision_centric_routes_of_the_training_houses(tmp_path):
    """... from another initialisation: LEVERS="routes+seed43" combines two levers' flags in one run."""
    env = _env(tmp_path, LEVERS="routes+seed43", STEPS="1", SELECT_STEPS="1", ROUTES_PER_HOUSE="2", ROUTES_DENSITY="1.0",
               TRAIN_SETS=TINY_TRAIN_SETS)
    env["TRAIN_BENCH"] = env["BENCH_DIR"]
    # houses large enough to have branching places (the tiny benchmark's 30-50 m2 houses have none)
    env["BENCH_SETS"] += " --set bench.houses_val_dev=1 --set bench.min_house_area_m2=80 --set bench.max_house_area_m2=100"
    res = _run(env)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    out = Path(env["OUT"])
    routes = out / "routes-data" / "episodes" / "train" / "train.json.gz"
    bench = Path(env["BENCH_DIR"])
    train_scenes = {e["scene_id"] for e in _episodes(bench / "episodes" / "train" / "train.json.gz")}
    built = _episodes(routes)
    assert built and {e["scene_id"] for e in built} <= train_scenes  # only the training houses
    run = out / "routes+seed43"
    resolved = yaml.safe_load((run / "config.resolved.yaml").read_text())
    assert resolved["train"]["data"] == ["synthetic:train", str(routes.parent)] and resolved["policy"]["seed"] == 43
    assert resolved["sim"]["scenes_dir"] == str(bench / "scenes")
    samples = json.loads((run / "samples.json").read_text())
    n_bench = len(_episodes(bench / "episodes" / "train" / "train.json.gz"))
    rollouts = resolved["train"]["recovery_rollouts"]  # each episode, benchmark or route, gets its recovery roll-outs
    assert samples["episodes"] == (1 + rollouts) * (n_bench + len(built))
    assert (run / "eval-val_dev-1" / "summary.json").is_file()
    again = _run(env)
    assert again.returncode == 0 and "skip: training routes+seed43" in again.stdout


def _episodes(path: Path) -> list[dict]:
    import gzip

    return json.loads(gzip.open(path).read())["episodes"]

"""Every ``configs/smoke/*`` preset really runs, through the CLI command it is meant for, on a tiny benchmark.

A preset that stops loading, names a missing checkpoint, or breaks its command fails here (fast suite),
not in a user's first run. Each preset runs with its own settings except the sizes: the benchmark is
a 3-house tiny one built once for the module, training does 2 updates on 64-px frames, evaluation runs
one short episode. A new smoke preset must be given a command in ``COMMAND`` (the last test checks it).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from panovln_cli.config.loader import presets_root

SMOKE = sorted(p.stem for p in (presets_root() / "smoke").glob("*.yaml"))

# the command each preset is written for (see commands/*.sh)
COMMAND = {
    "synthetic-bench": "build-data", "synthetic-bench-tiny": "build-data",
    "train-tiny": "train", "train-tiny-recovery": "train", "train-tiny-depth": "train",
    "train-tiny-depth-pos": "train", "train-tiny-panovggt": "train", "train-tiny-panovggt-pos": "train", "train-tiny-perspective": "train",
    "train-tiny-depth-pos-qwen3-vl": "train", "train-tiny-depth-pos-qwen2.5-vl": "train",
    "pretrain-panovggt-tiny": "geometry-pretrain",
    "eval-base": "eval", "eval-ablation": "eval", "eval-forward": "eval", "eval-oracle": "eval",
    "eval-random": "eval",
}


def _sets(pairs: dict) -> list[str]:
    out: list[str] = []
    for k, v in pairs.items():
        out += ["--set", f"{k}={v}"]
    return out


def _bench(root: Path) -> dict:
    return {"bench.synthetic_dir": root / "bench", "bench.houses_train": 1, "bench.houses_val_unseen": 1,
            "bench.houses_val_dev": 1, "bench.episodes_per_house": 2, "bench.val_seen_per_house": 1,
            "bench.val_unseen_per_house": 1, "bench.min_house_area_m2": 30, "bench.max_house_area_m2": 45,
            "bench.min_geodesic_m": 2.0, "bench.max_geodesic_m": 12.0}


SMALL_POLICY = {"policy.history_max_frames": 1, "policy.current_erp_size": "[128,64]",
                "policy.history_erp_size": "[64,32]", "sim.erp_height": 64}


@pytest.fixture(scope="module")
def tiny_root(tmp_path_factory):
    from panovln_cli.cli import main

    root = tmp_path_factory.mktemp("smoke-presets")
    assert main(["build-data", "-c", "smoke/synthetic-bench", *_sets(_bench(root)), "--out", str(root / "bench")]) == 0
    return root


def _args(preset: str, root: Path, out: Path) -> list[str]:
    cmd = COMMAND[preset]
    bench = _bench(root)
    if cmd == "build-data":
        return ["build-data", "-c", f"smoke/{preset}", *_sets({**bench, "bench.synthetic_dir": out}), "--out", str(out)]
    if cmd == "train":
        return ["train", "-c", f"smoke/{preset}", *_sets(bench), *_sets(SMALL_POLICY),
                *_sets({"train.per_device_batch": 2, "train.effective_batch": 2, "train.max_steps": 2,
                        "train.frame_cache_dir": root / "frames"}), "--out", str(out)]
    if cmd == "geometry-pretrain":
        return ["train", "--geometry-pretrain", "-c", f"smoke/{preset}", *_sets(bench),
                *_sets({"geometry_pretrain.steps": 2, "geometry_pretrain.batch": 2,
                        "geometry_pretrain.train_samples_per_house": 2, "geometry_pretrain.val_samples_per_house": 2,
                        **{f"geometry_pretrain.val_{k}": v for k, v in bench.items()}}), "--out", str(out)]
    return ["eval", "-c", f"smoke/{preset}", *_sets(bench), *_sets(SMALL_POLICY),
            *_sets({"bench.episodes": 1, "eval.max_steps": 12}), "--out", str(out)]


@pytest.mark.parametrize("preset", SMOKE)
def test_smoke_preset_runs(preset, tiny_root, tmp_path):
    from panovln_cli.cli import main

    if preset not in COMMAND:
        pytest.fail(f"configs/smoke/{preset}.yaml has no command in COMMAND: add the command it is written for")
    out = tmp_path / "out"
    assert main(_args(preset, tiny_root, out)) == 0, f"smoke/{preset} failed"
    cmd = COMMAND[preset]
    if cmd == "build-data":
        assert (out / "manifest.json").is_file()
    elif cmd == "train":
        assert (out / "final").is_dir() and (out / "metrics.jsonl").is_file()
        steps = [json.loads(line).get("step") for line in (out / "metrics.jsonl").read_text().splitlines()]
        assert 2 in steps
    elif cmd == "geometry-pretrain":
        assert list(out.glob("*.safetensors")), "the pretraining wrote no encoder checkpoint"
    else:
        summary = json.loads((out / "summary.json").read_text())
        assert summary["episodes"] == 1


def test_every_command_entry_is_a_preset():
    assert set(COMMAND) == set(SMOKE), "COMMAND and configs/smoke/ disagree"


def test_curriculum_runs_through_train(tiny_root, tmp_path, monkeypatch):
    """``train.curriculum_steps`` through the CLI on the recovery preset: the route lengths reach the trainer
    (recovery roll-outs count as their source route) and the curriculum draws the first steps' batches."""
    from panovln_cli.cli import main
    from panovln_cli.training import curriculum

    drawn: list[tuple[int, list[int]]] = []
    seen: list = []
    real = curriculum.Curriculum.batch

    def record(self, step, micro, size, rank=0):
        out = real(self, step, micro, size, rank)
        drawn.append((step, out))
        seen.append(self)
        return out

    monkeypatch.setattr(curriculum.Curriculum, "batch", record)
    out = tmp_path / "out"
    args = _args("train-tiny-depth-pos", tiny_root, out) + ["--set", "train.curriculum_steps=1",
                                                           "--set", "train.curriculum_start=0.5"]
    assert main(args) == 0
    assert drawn and {s for s, _ in drawn} == {0}  # only step 0 is in the curriculum
    samples = json.loads((out / "samples.json").read_text())
    n = samples["samples"]
    assert samples["sources"].get("recovery", 0) > 0
    difficulty = seen[0].difficulty
    assert len(difficulty) == n and len(set(difficulty)) > 1  # real route lengths, not one constant
    half = sorted(difficulty)[max(2, -(-n // 2)) - 1]  # eligible at step 0: the shorter half (>= one batch)
    assert all(difficulty[i] <= half for _, b in drawn for i in b)

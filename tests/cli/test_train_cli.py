"""``panovln train``: flags -> config, launcher errors, and (slow) the real pipeline on a tiny benchmark."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pytest

TINY_BENCH = ["--set", "bench.houses_train=1", "--set", "bench.houses_val_unseen=1",
              "--set", "bench.episodes_per_house=2", "--set", "bench.val_seen_per_house=1",
              "--set", "bench.min_house_area_m2=30", "--set", "bench.max_house_area_m2=45"]
TINY_TRAIN = ["--set", "policy.history_max_frames=1", "--set", "policy.current_erp_size=[128,64]",
              "--set", "policy.history_erp_size=[64,32]", "--set", "sim.erp_height=64",
              "--set", "train.per_device_batch=2", "--set", "train.effective_batch=2", "--set", "train.num_workers=0"]


def test_help_lists_the_flags(run_cli, capsys):
    assert run_cli("train", "--help") == 0
    out = capsys.readouterr().out
    for flag in ("--resume", "--dagger", "--nproc-per-node", "--nnodes", "--node-rank", "--rdzv-endpoint",
                 "--horizon", "--observation", "--sampling", "--max-steps"):
        assert flag in out


def test_flags_become_config_values(run_cli, monkeypatch, tmp_path):
    seen = {}

    def fake_run(loaded, out, *, resume, progress, command, announce):
        seen.update(cfg=loaded.config, out=out, resume=resume)

        class R:
            steps = total_steps = 1
            losses = [1.0]
            samples_per_s = 1.0
            final_dir = None

        return R()

    monkeypatch.setattr("panovln_cli.training.api.run_training", fake_run)
    rc = run_cli("train", "--out", str(tmp_path / "r"), "--horizon", "8", "--observation", "perspective",
                 "--sampling", "random", "--max-steps", "7", "--dagger", "2", "--resume")
    assert rc == 0
    c = seen["cfg"]
    assert (c.policy.horizon, c.policy.observation, c.data.sampling, c.train.max_steps, c.train.dagger_rounds) == \
        (8, "perspective", "random", 7, 2)
    assert seen["resume"] and str(seen["out"]).endswith("r")
    assert c.name == "smoke/train-tiny"  # the default preset


def test_resume_on_a_finished_run_says_so(run_cli, monkeypatch, tmp_path, capsys):
    def fake_run(loaded, out, *, resume, progress, command, announce):
        class R:  # what run_training returns when --resume finds every step done
            steps = total_steps = 6000
            losses = ()
            samples_per_s = 0.0
            final_dir = None

        return R()

    monkeypatch.setattr("panovln_cli.training.api.run_training", fake_run)
    assert run_cli("train", "--out", str(tmp_path / "r"), "--resume") == 0
    out = capsys.readouterr().out
    assert "already trained: 6000/6000" in out and "nan" not in out


@pytest.mark.parametrize("args", [
    ["--nnodes", "2", "--nproc-per-node", "2"],  # multi-node without a rendezvous endpoint
    ["--nnodes", "2", "--node-rank", "3", "--rdzv-endpoint", "h:1"],
    ["--set", "train.no_such_key=1"],
    ["--set", "train.warmup_ratio=2"],
])
def test_bad_usage_exits_2(run_cli, args, capsys):
    assert run_cli("train", *args) == 2
    assert capsys.readouterr().err.strip()


def test_paper_presets_resolve():
    from panovln_cli.config import load_config

    c = load_config("tables/train-r2r-rxr").config
    assert c.train.effective_batch == 128 and c.train.per_device_batch * c.train.grad_accum * 8 == 128
    assert c.policy.model_id == "Qwen/Qwen3.5-4B" and c.policy.geometry.encoder == "panovggt"
    for obs in ("erp", "perspective"):  # H and the observation are flags (commands/table_horizon_ablation.sh)
        for h in (1, 2, 4, 8, 12, 18, 24):
            c = load_config("tables/horizon-ablation/base", [f"policy.horizon={h}", f"policy.observation={obs}"]).config
            assert (c.policy.horizon, c.policy.observation, c.train.max_steps) == (h, obs, 4000)
            assert c.data.sampling == "random" and c.policy.geometry.encoder == "none"
            assert (c.cge.strategy, c.cge.fixed_k) == ("fixed", 6)
    for s in ("random", "decision"):
        c = load_config(f"tables/sampling-ablation/{s}").config
        assert c.data.sampling == s and c.policy.horizon == 18 and c.train.max_steps == 4000


@pytest.mark.slow
def test_tiny_pipeline_and_torchrun_two_ranks(run_cli, tmp_path, capsys):
    bench = ["--set", f"bench.synthetic_dir={tmp_path / 'bench'}"] + TINY_BENCH + TINY_TRAIN
    out = tmp_path / "run"
    rc = run_cli("train", "--out", str(out), "--max-steps", "2", *bench)
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    prior = json.loads((out / "samples.json").read_text())["input_free_prior"]
    assert 0 < prior["nll"] < math.log(4) and prior["context"] == 8  # below a uniform guess
    said = captured.out + captured.err
    assert f"{prior['nll']:.3f}" in said and "ignores its inputs" in said
    recs = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in recs if r["event"] == "step"] == [1, 2]
    assert (out / "final" / "panovln_policy.json").is_file()
    # torchrun, 2 CPU processes (gloo): both ranks train the same 2 steps
    env = dict(os.environ, OMP_NUM_THREADS="1")
    out2 = tmp_path / "ddp"
    cmd = [sys.executable, "-m", "panovln_cli", "train", "--nproc-per-node", "2", "--out", str(out2),
           "--max-steps", "2", *bench, "--set", f"train.frame_cache_dir={out / 'frames'}"]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    recs = [json.loads(line) for line in (out2 / "metrics.jsonl").read_text().splitlines()]
    assert recs[0]["world_size"] == 2 and recs[0]["effective_batch"] == 2 * 2
    assert (out2 / "final" / "model.safetensors").is_file()


def test_dagger_round_end_to_end(run_cli, tmp_path, capsys):
    """train -> roll out the mixture in the simulator -> relabel with the expert -> retrain on the aggregate."""
    bench = ["--set", f"bench.synthetic_dir={tmp_path / 'bench'}"] + TINY_BENCH + TINY_TRAIN
    out = tmp_path / "run"
    rc = run_cli("train", "--out", str(out), "--max-steps", "1", "--dagger", "1", *bench,
                 "--set", "train.dagger_beta=[0.5]", "--set", "eval.max_steps=24", "--set", "cge.strategy=fixed",
                 "--set", "cge.fixed_k=4")
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert "DAgger round 1" in captured.out + captured.err
    roll = json.loads((out / "dagger-r1" / "rollouts.rank0.json").read_text())
    assert roll["stats"]["beta"] == 0.5 and roll["stats"]["episodes"] == 2 == len(roll["rollouts"])
    dagger = [s for s in roll["samples"] if s["source"] == "dagger"]
    assert dagger and all(len(s["target"]) == 18 for s in dagger)
    for r in roll["rollouts"]:  # the visited trajectory is recorded, at most eval.max_steps actions
        assert 1 <= len(r["record"]["actions"]) <= 24
        assert len(r["record"]["positions"]) == len(r["record"]["rotations"])
    # the retraining phase ran on the aggregate and wrote its own final policy
    recs = [json.loads(line) for line in (out / "dagger-r1" / "metrics.jsonl").read_text().splitlines()]
    start = next(r for r in recs if r["event"] == "start")
    base = json.loads((out / "samples.json").read_text())["samples"]
    assert start["samples"] == base + len(roll["samples"])
    assert (out / "dagger-r1" / "final" / "panovln_policy.json").is_file()


def test_train_tracker_missing_extra_exit_2(tmp_path, monkeypatch, capsys):
    import sys as _sys

    from panovln_cli.cli import main as _main

    monkeypatch.setitem(_sys.modules, "wandb", None)
    rc = _main(["train", "--set", "train.tracker=wandb", "--out", str(tmp_path / "t")])
    assert rc == 2
    err = capsys.readouterr().err
    assert 'pip install "panovln[wandb]"' in err and "train.tracker=wandb" in err
    assert not (tmp_path / "t").exists()


def test_dagger_rounds_start_from_a_checkpoint_without_an_expert_phase(run_cli, tmp_path, capsys):
    """train.dagger_init: the rounds start from a trained policy (e.g. the shipped navigator); no
    behaviour-cloning updates run."""
    bench = ["--set", f"bench.synthetic_dir={tmp_path / 'bench'}"] + TINY_BENCH + TINY_TRAIN
    first = tmp_path / "bc"
    assert run_cli("train", "--out", str(first), "--max-steps", "1", *bench) == 0
    out = tmp_path / "run"
    rc = run_cli("train", "--out", str(out), "--max-steps", "1", "--dagger", "1", *bench,
                 "--set", f"train.dagger_init={first / 'final'}", "--set", "train.dagger_beta=[0.5]",
                 "--set", "eval.max_steps=24", "--set", "cge.strategy=fixed", "--set", "cge.fixed_k=4")
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert "no expert phase" in captured.out + captured.err
    assert not (out / "final").exists() and not (out / "checkpoints").exists()  # no BC updates
    assert (out / "dagger-r1" / "final" / "panovln_policy.json").is_file()


def test_dagger_init_with_other_settings_or_no_rounds_exits_2_before_any_work(run_cli, tmp_path, capsys):
    from panovln_cli.config import load_config
    from panovln_cli.training.api import build_policy

    ckpt = tmp_path / "ckpt"
    build_policy(load_config("smoke/train-tiny").config)[0].save_pretrained(str(ckpt))
    bench = ["--set", f"bench.synthetic_dir={tmp_path / 'bench'}"]
    assert run_cli("train", "--out", str(tmp_path / "x"), "--dagger", "1", *bench, "--horizon", "8",
                   "--set", f"train.dagger_init={ckpt}") == 2
    err = capsys.readouterr().err
    assert "policy.horizon: 8 here, 18 in the checkpoint" in err and "train.dagger_init" in err
    assert run_cli("train", "--out", str(tmp_path / "y"), *bench, "--set", f"train.dagger_init={ckpt}") == 2
    assert "--dagger" in capsys.readouterr().err
    assert run_cli("train", "--out", str(tmp_path / "z"), "--dagger", "1", *bench,
                   "--set", f"train.dagger_init={tmp_path / 'nothing'}") == 2
    assert not (tmp_path / "bench").exists()  # refused before the benchmark was built

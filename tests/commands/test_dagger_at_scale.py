"""``commands/dagger_at_scale.sh``: DAgger rounds from a checkpoint, per-round val_dev evaluation paired
against it — the plumbing, for real, on a seconds-scale benchmark (1 round, 1 update, 2 episodes)."""

from __future__ import annotations

import subprocess
from pathlib import Path

from commands.test_cpu_paper import ROOT, _env, _stamps

SCRIPT = ROOT / "commands" / "dagger_at_scale.sh"
SIZES = ["policy.history_max_frames=1", "sim.erp_height=64", "policy.current_erp_size=[128,64]",
         "policy.history_erp_size=[64,32]"]


def _run(env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(SCRIPT)], env=env, cwd=ROOT, capture_output=True, text=True, timeout=1800)


def test_rounds_from_a_checkpoint_evaluate_pair_and_resume(tmp_path):
    from panovln_cli.config import load_config
    from panovln_cli.training.api import build_policy

    init = tmp_path / "init"
    build_policy(load_config("smoke/train-tiny", SIZES).config)[0].save_pretrained(str(init))
    env = _env(tmp_path, INIT=str(init), PRESET="smoke/train-tiny", ROUNDS="1", STEPS="1", DAGGER_EPISODES="2", BALANCE="true",
               TRAIN_SETS=" ".join(f"--set {kv}" for kv in SIZES))
    env["BENCH_SETS"] += " " + " ".join(f"--set {kv}" for kv in SIZES)
    res = _run(env)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    out = Path(env["OUT"])
    assert (out / "dagger-r1" / "final" / "panovln_policy.json").is_file() and not (out / "final").exists()
    assert "class-balanced: kept" in " ".join((res.stdout + res.stderr).split())  # rich may wrap the line
    for tag in ("init", "r1"):
        assert (out / f"eval-val_dev-{tag}" / "summary.json").is_file()
    paired = (out / "paired-r1" / "metrics.md").read_text()
    assert "A − B" in paired and "eval-val_dev-r1" in paired and "eval-val_dev-init" in paired
    assert "stop prec" in (out / "behaviour.md").read_text()
    stamps = _stamps(out)
    again = _run(env)
    assert again.returncode == 0 and "skip: training" in again.stdout
    assert _stamps(out) == stamps


def test_a_missing_init_checkpoint_fails_before_any_work(tmp_path):
    env = _env(tmp_path, INIT=str(tmp_path / "nothing"))
    res = _run(env)
    assert res.returncode == 2 and "not a policy checkpoint" in res.stderr
    assert not Path(env["OUT"]).exists()

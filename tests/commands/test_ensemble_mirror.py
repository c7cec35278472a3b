"""``commands/ensemble_mirror.sh``: the ensemble / mirror-augmentation recipe's plumbing, for real, on a
seconds-scale benchmark: both runs train 2 updates (the shipped navigator's sizes, so the seed-43 run can join
the shipped navigator's ensemble), the final checkpoints are evaluated on 2 val_dev episodes as the ensemble
member, the mirror-augmented navigator and the same with mirror TTA, beside the default; the paired table is
written, and a second invocation does nothing again."""

from __future__ import annotations

import subprocess
from pathlib import Path

import yaml

from commands.test_cpu_paper import ROOT, _env, _stamps

SCRIPT = ROOT / "commands" / "ensemble_mirror.sh"


def _run(env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(SCRIPT)], env=env, cwd=ROOT, capture_output=True, text=True, timeout=1800)


def test_ensemble_mirror_recipe_trains_evaluates_and_resumes(tmp_path):
    env = _env(tmp_path, STEPS="2", SELECT_STEPS="2", IN_PROGRESS=str(tmp_path / "none"),
               TRAIN_SETS="--set train.save_every=1")
    env["BENCH_SETS"] += " --set bench.houses_val_dev=1"
    res = _run(env)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    out = Path(env["OUT"])
    for name in ("seed43", "mirror-aug"):
        assert (out / name / "final").is_dir()
    seed = yaml.safe_load((out / "seed43" / "config.resolved.yaml").read_text())
    mirror = yaml.safe_load((out / "mirror-aug" / "config.resolved.yaml").read_text())
    assert seed["policy"]["seed"] == 43 and mirror["train"]["mirror_augment"] is True
    runs = ["default-val_dev", "ensemble-2-val_dev", "mirror-aug-2-val_dev", "mirror-aug-tta-2-val_dev"]
    for run in runs:
        assert (out / run / "summary.json").is_file(), run
    ens = yaml.safe_load((out / "ensemble-2-val_dev" / "config.resolved.yaml").read_text())["policy"]
    assert ens["ensemble"] == [str(out / "seed43" / "final")] and ens["checkpoint"].endswith("tiny-synthetic-depth")
    tta = yaml.safe_load((out / "mirror-aug-tta-2-val_dev" / "config.resolved.yaml").read_text())["policy"]
    assert tta["mirror_tta"] is True and tta["stop_verifier"].endswith("tiny-goal-room-verifier")
    table = (out / "ensemble-mirror.md").read_text()
    assert "A − B" in table and "Navigator behaviour" in table and all(r in table for r in runs)
    stamps = _stamps(out)
    again = _run(env)
    assert again.returncode == 0, again.stderr[-4000:]
    assert _stamps(out) == stamps  # nothing trained or evaluated again

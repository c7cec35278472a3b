"""``panovln eval``: flags -> config, run dir, final table, clear errors (exit 2)."""

from __future__ import annotations

import json
from pathlib import Path

import click
import pytest

from evaluation.eval_fakes import PlaneSim, episodes, patch_evaluation
from panovln_cli.cli import main
from panovln_cli.cli.eval_cmd import default_policy_overrides, flag_overrides
from panovln_cli.evaluation import evaluate as ev


@pytest.fixture
def fake(monkeypatch):
    eps = episodes(5)
    patch_evaluation(monkeypatch, eps, PlaneSim)
    return eps


def test_flags_map_to_overrides():
    got = flag_overrides("rxr", "val_seen", False, 6, False, None, "ck/dir", "habitat", 10, 2)
    assert got == ["bench.name=rxr", "bench.split=val_seen", "cge.strategy=fixed", "cge.fixed_k=6",
                   "policy.name=panovln", "policy.checkpoint=ck/dir", "sim.backend=habitat", "bench.episodes=10",
                   "eval.workers=2"]
    assert flag_overrides(None, None, False, None, True, "random", None, None, None, None) == [
        "cge.strategy=random", "policy.name=random"]
    with pytest.raises(click.UsageError):
        flag_overrides(None, None, True, 3, False, None, None, None, None, None)


def test_default_policy_is_the_shipped_checkpoint_else_the_oracle(monkeypatch, tmp_path):
    import panovln_cli.policy.shipped as ps

    shipped = Path(ps.__file__).resolve().parents[3] / ps.SHIPPED_CHECKPOINT
    assert (shipped / "panovln_policy.json").is_file()  # the source tree ships the tiny checkpoint
    more, notice = default_policy_overrides(None, (), [])
    assert more[0] == "policy.name=panovln" and Path(more[1].split("=", 1)[1]).resolve() == shipped.resolve()
    assert "tiny-synthetic" in notice
    verifier = Path(ps.__file__).resolve().parents[3] / ps.SHIPPED_VERIFIER
    assert more[2].startswith("policy.stop_verifier=") and Path(more[2].split("=", 1)[1]).resolve() == verifier.resolve()
    assert more[3] == "policy.stop_verifier_threshold=0.9" and "stop verifier" in notice
    mine, _ = default_policy_overrides(None, ("policy.stop_verifier_threshold=0.5",), [])
    assert mine[2] == more[2] and len(mine) == 3  # the user's threshold stands
    off, notice = default_policy_overrides(None, ("policy.stop_verifier=null",), [])
    assert len(off) == 2  # the user's choice stands
    monkeypatch.setattr(ps, "DEFAULT_VERIFIERS", ())
    more, notice = default_policy_overrides(None, (), [])
    assert len(more) == 2 and "stop verifier" not in notice
    monkeypatch.setattr(ps, "DEFAULT_CHECKPOINTS", (str(tmp_path / "missing"), str(tmp_path)))  # no policy file
    more, notice = default_policy_overrides(None, (), [])
    assert more == ["policy.name=oracle"] and "oracle" in notice
    assert default_policy_overrides(None, (), ["policy.name=forward"]) == ([], None)
    assert default_policy_overrides("smoke/x", (), []) == ([], None)


def test_eval_runs_and_prints_table(fake, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["eval", "--policy", "oracle", "--cge", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert "SR" in cap.out and "100.0" in cap.out
    assert f"run directory: {out}" in cap.err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 5 and summary["SR"] == 100.0
    # the command as typed, also when main(argv) runs in-process (not pytest's sys.argv)
    assert json.loads((out / "meta.json").read_text())["command"] == ["panovln", "eval", "--policy", "oracle",
                                                                       "--cge", "--out", str(out)]


def test_eval_with_no_arguments_and_no_checkpoint_uses_the_oracle(fake, tmp_path, monkeypatch, capsys):
    import panovln_cli.policy.shipped as ps

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(ps, "DEFAULT_CHECKPOINTS", ())
    assert main(["eval", "--episodes", "2"]) == 0
    err = capsys.readouterr().err
    assert "oracle" in err
    runs = list((tmp_path / "runs").glob("eval-*"))
    assert len(runs) == 1 and (runs[0] / "summary.json").exists()


def test_missing_r2r_data_is_exit_2_with_synthetic_hint(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc = main(["eval", "--bench", "r2r", "--policy", "oracle", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert rc == 2
    assert "synthetic" in err and "R2R" in err


def test_missing_habitat_is_exit_2(tmp_path, capsys, monkeypatch):
    eps = episodes(2)
    monkeypatch.setattr(ev, "load_episodes", lambda cfg, progress=None, build=True: (eps, None))
    rc = main(["eval", "--sim", "habitat", "--policy", "oracle", "--out", str(tmp_path / "h")])
    err = capsys.readouterr().err
    assert rc == 2 and "habitat" in err and "synthetic" in err


def test_long_run_path_is_printed_whole_without_a_terminal(fake, tmp_path, capsys):
    # CI has no terminal: rich used to wrap at 80 columns and split the path a user copies
    out = tmp_path / ("a-rather-long-experiment-directory-name-" * 3) / "[cge]-run"
    assert main(["eval", "--policy", "oracle", "--episodes", "1", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"run directory: {out}\n" in err
    assert f"-> {out}\n" in err  # the header line too


def test_batch_flag_sets_eval_batch_and_bad_values_exit_2(fake, tmp_path, capsys):
    assert flag_overrides(None, None, False, None, False, None, None, None, None, None, 4) == ["eval.batch=4"]
    out = tmp_path / "b"
    assert main(["eval", "--policy", "random", "--batch", "3", "--workers", "1", "--out", str(out)]) == 0
    cfg = (out / "config.resolved.yaml").read_text()
    assert "batch: 3" in cfg
    capsys.readouterr()
    assert main(["eval", "--policy", "random", "--batch", "0", "--out", str(tmp_path / "z")]) == 2
    assert "--batch" in capsys.readouterr().err
    assert main(["eval", "--policy", "random", "--set", "eval.batch=0", "--out", str(tmp_path / "z2")]) == 2
    assert "eval.batch" in capsys.readouterr().err


def test_eval_tracker_missing_extra_exit_2(tmp_path, monkeypatch, capsys):
    import sys as _sys

    from panovln_cli.cli import main as _main

    monkeypatch.setitem(_sys.modules, "wandb", None)
    out = tmp_path / "e"
    assert _main(["eval", "--policy", "oracle", "--set", "eval.tracker=wandb", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert 'pip install "panovln[wandb]"' in err and "eval.tracker=wandb" in err and not out.exists()

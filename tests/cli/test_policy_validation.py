"""``policy.name`` and an explicit ``policy.checkpoint`` are checked right after the config is loaded by
the commands that build the policy (eval, serve-robot --server, train): exit 2 naming the field, the
allowed names and the fix, before any benchmark is built or run directory is made (issue 17)."""

from __future__ import annotations

from pathlib import Path

import pytest


def _nothing_made(tmp_path: Path) -> None:
    assert not (tmp_path / "out").exists() and not (tmp_path / "bench").exists()


def _bench(tmp_path: Path) -> list[str]:
    return ["--set", f"bench.synthetic_dir={tmp_path / 'bench'}", "--out", str(tmp_path / "out")]


@pytest.mark.parametrize("args", [["--set", "policy.name=oracel"], ["-c", "smoke/eval-base", "--set", "policy.name=nope"]])
def test_eval_unknown_policy_name(run_cli, tmp_path, capsys, args):
    assert run_cli("eval", *args, *_bench(tmp_path)) == 2
    err = capsys.readouterr().err
    assert "policy.name" in err and "not a registered policy" in err
    for name in ("forward", "oracle", "panovln", "random"):
        assert name in err
    assert "--policy NAME" in err
    _nothing_made(tmp_path)


def test_eval_missing_checkpoint(run_cli, tmp_path, capsys):
    missing = tmp_path / "no-such-checkpoint"
    assert run_cli("eval", "--checkpoint", str(missing), *_bench(tmp_path)) == 2
    err = capsys.readouterr().err
    assert "policy.checkpoint" in err and "not found" in err and str(missing) in err and "--checkpoint DIR" in err
    _nothing_made(tmp_path)


def test_eval_preset_placeholder_checkpoint_fails_before_the_benchmark(run_cli, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the placeholder checkpoints/... does not exist here
    assert run_cli("eval", "-c", "tables/main/r2r-panovln", "--out", str(tmp_path / "out")) == 2
    err = capsys.readouterr().err
    assert "policy.checkpoint" in err and "r2r-panovln.yaml" in err and "placeholder" in err
    _nothing_made(tmp_path)


def test_eval_directory_that_is_not_a_checkpoint_names_the_ones_inside(run_cli, tmp_path, capsys):
    run = tmp_path / "train-run"
    (run / "final").mkdir(parents=True)
    (run / "final" / "panovln_policy.json").write_text("{}")
    assert run_cli("eval", "--checkpoint", str(run), *_bench(tmp_path)) == 2
    err = capsys.readouterr().err
    assert "not a PanoVLN checkpoint" in err and str(run / "final") in err
    _nothing_made(tmp_path)


def test_serve_robot_server_missing_checkpoint(run_cli, tmp_path, capsys):
    assert run_cli("serve-robot", "--server", "--checkpoint", str(tmp_path / "nope"), "--port", "0") == 2
    err = capsys.readouterr().err
    assert "policy.checkpoint" in err and "not found" in err


def test_serve_robot_server_unknown_policy(run_cli, capsys):
    assert run_cli("serve-robot", "--server", "--policy", "orcale", "--port", "0") == 2
    err = capsys.readouterr().err
    assert "policy.name" in err and "oracle" in err


def test_train_missing_initial_checkpoint(run_cli, tmp_path, capsys):
    out = tmp_path / "out"
    assert run_cli("train", "--set", f"policy.checkpoint={tmp_path / 'nope'}", "--out", str(out)) == 2
    err = capsys.readouterr().err
    assert "policy.checkpoint" in err and "not found" in err
    assert not out.exists()


def test_presets_show_does_not_check_the_checkpoint(run_cli, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_cli("presets", "show", "tables/main/r2r-panovln") == 0
    assert "checkpoints/panovln-qwen3.5-4b" in capsys.readouterr().out

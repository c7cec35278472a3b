"""``panovln metrics``: recompute from records, reproduce summary.json, formats, --realworld."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from evaluation.eval_fakes import PlaneSim, episodes, patch_evaluation
from panovln_cli.cli import main
from panovln_cli.metrics.nav import SUMMARY_KEYS


@pytest.fixture
def runs(monkeypatch, tmp_path):
    patch_evaluation(monkeypatch, episodes(6), PlaneSim)
    a, b = str(tmp_path / "oracle"), str(tmp_path / "random")
    assert main(["eval", "--policy", "oracle", "--out", a]) == 0
    assert main(["eval", "--policy", "random", "--fixed", "6", "--out", b]) == 0
    return a, b


def test_json_reproduces_summary(runs, capsys):
    a, b = runs
    capsys.readouterr()
    assert main(["metrics", a, b, "--format", "json"]) == 0
    cap = capsys.readouterr()
    obj = json.loads(cap.out)
    assert list(obj) == ["runs", "bootstrap"] and len(obj["runs"]) == 2  # DESIGN §4.5 plus the intervals
    for entry, run in zip(obj["runs"], runs):
        assert tuple(entry)[:len(SUMMARY_KEYS)] == SUMMARY_KEYS
        assert {k: entry[k] for k in SUMMARY_KEYS} == json.loads(Path(run, "summary.json").read_text())
        assert set(entry) - set(SUMMARY_KEYS) == {"OS_ci", "SR_ci", "SPL_ci", "nDTW_ci", "SDTW_ci"}
    assert "warning" not in cap.err
    assert main(["metrics", a, b, "--format", "json", "--no-ci"]) == 0  # exactly §4.5
    obj = json.loads(capsys.readouterr().out)
    assert list(obj) == ["runs"] and obj["runs"] == [json.loads(Path(r, "summary.json").read_text()) for r in runs]


def test_formats(runs, capsys):
    a, b = runs
    for fmt, probe in (("md", "| strategy | NE | OS | SR | SPL | nDTW |"), ("csv", "strategy,NE,OS,SR,SPL,nDTW"),
                       ("latex", r"\toprule"), ("table", "SR")):
        capsys.readouterr()
        assert main(["metrics", a, b, "--format", fmt]) == 0
        assert probe in capsys.readouterr().out, fmt


def test_disagreement_warns_and_strict_fails(runs, capsys, tmp_path):
    a, _ = runs
    path = Path(a, "episodes.jsonl")
    lines = path.read_text().splitlines()
    rec = json.loads(lines[0])
    rec["spl"] = 0.123
    lines[0] = json.dumps(rec)
    path.write_text("\n".join(lines) + "\n")
    capsys.readouterr()
    assert main(["metrics", a, "--format", "json"]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "spl" in err
    assert main(["metrics", a, "--strict"]) == 1


def test_fastdtw_option_and_missing_run(runs, capsys, tmp_path):
    a, _ = runs
    capsys.readouterr()
    assert main(["metrics", a, "--dtw", "fastdtw", "--format", "json"]) == 0
    assert "fastdtw" in capsys.readouterr().err
    assert main(["metrics", str(tmp_path / "nope")]) == 2


def test_realworld(tmp_path, capsys):
    ev_ = [{"t": 0.0, "event": "start", "setting": "Hallway"}, {"t": 0.0, "event": "pose", "position": [0, 0, 0]},
           {"t": 0.0, "event": "request", "call": 0}, {"t": 1.0, "event": "response", "call": 0, "latency_s": 0.7},
           {"t": 1.0, "event": "motion_start"}, {"t": 5.0, "event": "motion_end"},
           {"t": 5.0, "event": "pose", "position": [1, 0, 0]}, {"t": 10.0, "event": "end", "reason": "stop",
                                                                 "success": True, "ne": 0.8}]
    p = tmp_path / "trial.jsonl"
    p.write_text("".join(json.dumps(e) + "\n" for e in ev_))
    assert main(["metrics", "--realworld", str(p), "--format", "json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["trials"][0]["Time"] == 10.0 and obj["trials"][0]["Speed"] == pytest.approx(10.0)
    assert obj["trials"][0]["Pauses"] == 1 and obj["mean"]["Calls"] == 1
    assert main(["metrics", "--realworld", str(p)]) == 0
    assert "Hallway" in capsys.readouterr().out


def test_out_dir_gets_the_rendered_file(runs, tmp_path, capsys):
    a, _ = runs
    assert main(["metrics", a, "--format", "latex", "--out", str(tmp_path / "tab")]) == 0
    assert r"\bottomrule" in (tmp_path / "tab" / "metrics.tex").read_text()


def test_torn_log_is_reported_not_silently_shortened(runs, capsys):
    a, _ = runs
    log = Path(a, "episodes.jsonl")
    data = log.read_bytes()
    log.write_bytes(data[:-200])  # the last record torn (a killed writer / full disk)
    capsys.readouterr()
    assert main(["metrics", a, "--format", "json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["runs"][0]["episodes"] == 5
    assert "holds 5 episode record(s) but summary.json counted 6" in cap.err


@pytest.mark.parametrize("extra", [[], ["--set", "eval.dtw=exact"], ["-c", "base/cpu"]])
def test_dtw_with_realworld_is_a_usage_error(extra, tmp_path, capsys):
    from panovln_cli.cli import main

    assert main(["metrics", "--realworld", str(tmp_path / "TRIAL.jsonl"), "--dtw", "exact", *extra]) == 2
    assert "--dtw applies to eval runs" in capsys.readouterr().err

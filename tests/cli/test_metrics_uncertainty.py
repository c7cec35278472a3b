"""``panovln metrics``: 95% bootstrap intervals per run and paired A − B, in every format.

The runs are hand-made (``tests/metrics/handmade_runs.py``: "S" success, "F" failure); the expected
intervals are reasoned in ``tests/metrics/test_intervals.py``: all successes [100, 100], one success
in two [0, 100], A = SSFF against B = FFFF on the same ids +50 [0, 100], B = A +0 [0, 0].
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest

from metrics.handmade_runs import make_run
from panovln_cli.cli import main
from panovln_cli.metrics.nav import SUMMARY_KEYS

CI_KEYS = ("OS_ci", "SR_ci", "SPL_ci", "nDTW_ci", "SDTW_ci")


@pytest.fixture
def runs(tmp_path):
    return {name: make_run(tmp_path / name, kinds) for name, kinds in
            (("all", "SSSS"), ("half", "SF"), ("a", "SSFF"), ("b", "FFFF"))}


def metrics_json(capsys, *args):
    capsys.readouterr()
    assert main(["metrics", *args, "--format", "json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_adds_intervals_after_the_design_keys(runs, capsys):
    obj = metrics_json(capsys, runs["all"], runs["half"])
    assert list(obj) == ["runs", "bootstrap"]
    assert obj["bootstrap"] == {"method": "percentile bootstrap, episodes resampled with replacement", "level": 0.95,
                                "resamples": 2000, "seed": 0}
    for entry, run in zip(obj["runs"], (runs["all"], runs["half"])):
        assert tuple(entry) == SUMMARY_KEYS + CI_KEYS  # DESIGN §4.5 keys as they were, then the intervals
        assert {k: entry[k] for k in SUMMARY_KEYS} == json.loads(Path(run, "summary.json").read_text())
    everything, half = obj["runs"]
    assert all(everything[k] == [100.0, 100.0] for k in CI_KEYS)
    assert half["SR_ci"] == [0.0, 100.0] and half["nDTW_ci"] == [100.0, 100.0]


def test_no_ci_is_exactly_design_4_5(runs, capsys):
    obj = metrics_json(capsys, runs["all"], runs["half"], "--no-ci")
    assert list(obj) == ["runs"]
    assert obj["runs"] == [json.loads(Path(r, "summary.json").read_text()) for r in (runs["all"], runs["half"])]


def test_seed_and_resamples(runs, capsys, tmp_path):
    run = make_run(tmp_path / "mixed", "SFSFFSFFFFSFSSFFFFFS")
    a = metrics_json(capsys, run, "--seed", "1", "--resamples", "300")
    assert a["bootstrap"]["seed"] == 1 and a["bootstrap"]["resamples"] == 300
    assert metrics_json(capsys, run, "--seed", "1", "--resamples", "300") == a  # seeded
    assert main(["metrics", run, "--resamples", "0"]) == 2


@pytest.mark.parametrize("fmt, probes", [
    ("md", ["| run | NE | OS | SR | SPL | nDTW |", "**95% bootstrap intervals: value [lo, hi] (episodes resampled; "
            "2000 resamples, seed 0)**", "| all | 4 | 100.0 [100.0, 100.0] | 100.0 [100.0, 100.0] |",
            "| half | 2 | 50.0 [0.0, 100.0] | 50.0 [0.0, 100.0] | 50.0 [0.0, 100.0] | 100.0 [100.0, 100.0] | "
            "50.0 [0.0, 100.0] |"]),
    ("latex", [r"SR\_lo & SR\_hi", r"half & 2 & 50.0 & 0.0 & 100.0 & 50.0 & 0.0 & 100.0", "% 95% bootstrap"]),
    ("table", ["95% bootstrap intervals: value [lo, hi]", "50.0 [0.0, 100.0]"]),
])
def test_every_format_shows_the_intervals(runs, capsys, fmt, probes, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # short run names: the folder names
    capsys.readouterr()
    assert main(["metrics", "all", "half", "--format", fmt]) == 0
    out = capsys.readouterr().out
    for p in probes:
        assert p in out, (fmt, p)


def test_csv_has_lo_hi_columns(runs, capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    assert main(["metrics", "all", "half", "--format", "csv"]) == 0
    main_block, ci_block = capsys.readouterr().out.split("\n\n")
    assert main_block.startswith("run,NE,OS,SR,SPL,nDTW\n")
    rows = list(csv.DictReader(io.StringIO(ci_block)))
    assert list(rows[0])[:5] == ["run", "episodes", "OS", "OS_lo", "OS_hi"] and "SDTW_hi" in rows[0]
    assert (rows[1]["run"], rows[1]["SR"], rows[1]["SR_lo"], rows[1]["SR_hi"]) == ("half", "50.0", "0.0", "100.0")


def test_paired_in_every_format(runs, capsys, monkeypatch, tmp_path):
    obj = metrics_json(capsys, runs["a"], runs["b"], "--paired")
    (p,) = obj["paired"]
    assert (p["a"], p["b"], p["episodes"], p["dropped_a"], p["dropped_b"]) == (runs["a"], runs["b"], 4, 0, 0)
    assert p["SR"] == 50.0 and p["SR_ci"] == [0.0, 100.0] and p["nDTW"] == 0.0 and p["nDTW_ci"] == [0.0, 0.0]
    monkeypatch.chdir(tmp_path)
    for fmt, probe in (("md", "| a − b | 4 | 0 | 0 | +50.0 [0.0, 100.0] | +50.0 [0.0, 100.0] | +50.0 [0.0, 100.0] "
                              "| +0.0 [0.0, 0.0] | +50.0 [0.0, 100.0] |"),
                       ("csv", "A,B,episodes,dropped_a,dropped_b,OS,OS_lo,OS_hi,SR,SR_lo,SR_hi,SPL"),
                       ("csv", "a,b,4,0,0,50.0,0.0,100.0,50.0,0.0,100.0"),
                       ("latex", r"a & b & 4 & 0 & 0 & 50.0 & 0.0 & 100.0"),
                       ("table", "+50.0 [0.0, 100.0]")):
        capsys.readouterr()
        assert main(["metrics", "a", "b", "--paired", "--format", fmt]) == 0
        assert probe in capsys.readouterr().out, fmt


def test_paired_identical_runs_and_several_runs(runs, capsys, tmp_path):
    twin = make_run(tmp_path / "twin", "SSFF")
    obj = metrics_json(capsys, runs["a"], twin, runs["b"], "--paired", "--no-ci")
    assert list(obj) == ["runs", "bootstrap", "paired"]  # the first run against each later one
    same, other = obj["paired"]
    assert (same["b"], other["b"]) == (twin, runs["b"])
    assert all(same[m] == 0.0 and same[f"{m}_ci"] == [0.0, 0.0] for m in ("OS", "SR", "SPL", "nDTW", "SDTW"))


def test_paired_on_shared_ids_says_what_it_left_out(tmp_path, capsys):
    a = make_run(tmp_path / "a", "SSFF", first_id=1)  # ids 1-4
    b = make_run(tmp_path / "b", "FFFFFF", first_id=3)  # ids 3-8
    capsys.readouterr()
    assert main(["metrics", a, b, "--paired", "--format", "json"]) == 0
    cap = capsys.readouterr()
    (p,) = json.loads(cap.out)["paired"]
    assert (p["episodes"], p["dropped_a"], p["dropped_b"], p["SR"]) == (2, 2, 4, 0.0)
    assert "on their 2 shared episode(s); left out: 2 of A's, 4 of B's" in cap.err


def test_paired_errors(tmp_path, capsys, runs):
    a = make_run(tmp_path / "x", "SS", first_id=1)
    b = make_run(tmp_path / "y", "SS", first_id=10)
    capsys.readouterr()
    assert main(["metrics", a, b, "--paired"]) == 2
    assert "share no episode id: there is nothing to pair" in capsys.readouterr().err
    assert main(["metrics", a, "--paired"]) == 2
    assert "--paired needs two runs or more" in capsys.readouterr().err
    assert main(["metrics", "--realworld", str(tmp_path / "t.jsonl"), "--paired"]) == 2
    assert "--paired compares eval runs" in capsys.readouterr().err


def test_behaviour_follows_the_output_format(runs, capsys, tmp_path):
    """--behaviour in json is a key of the one document; md/csv/latex append a table in that format."""
    obj = metrics_json(capsys, runs["all"], runs["half"], "--behaviour")
    assert list(obj) == ["runs", "bootstrap", "behaviour"]
    assert set(obj["behaviour"]) == {runs["all"], runs["half"]}
    assert obj["behaviour"][runs["all"]]["SR"] == 100.0 and obj["behaviour"][runs["half"]]["episodes"] == 2
    for fmt, marker in (("md", "| run | episodes | SR [95% CI]"), ("csv", "run,episodes,SR [95% CI]"),
                        ("latex", r"\begin{tabular}")):
        capsys.readouterr()
        assert main(["metrics", runs["half"], "--behaviour", "--format", fmt, "--out", str(tmp_path / fmt)]) == 0
        out = capsys.readouterr().out
        assert marker in out and "┃" not in out  # no rich box in a machine format
        assert "50.0 [0.0, 100.0]" in out
        ext = {"md": "md", "csv": "csv", "latex": "tex"}[fmt]
        assert (tmp_path / fmt / f"metrics.{ext}").read_text() == out

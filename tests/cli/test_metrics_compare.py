"""``panovln metrics RUN… --compare TABLE``: our runs next to the paper's rows, in every format."""

from __future__ import annotations

import csv
import io
import json

import pytest

from metrics.handmade_runs import make_run
from panovln_cli.cli import main


@pytest.fixture
def runs(tmp_path, monkeypatch):
    """Two fixed-k runs (labelled like the paper's rows) and a CGE run; cwd = their folder."""
    monkeypatch.chdir(tmp_path)
    make_run(tmp_path / "f6", "SSFF", overrides=["cge.strategy=fixed", "cge.fixed_k=6"])  # SR 50, OS 50
    make_run(tmp_path / "f18", "SFFF", overrides=["cge.strategy=fixed", "cge.fixed_k=18"])  # SR 25
    make_run(tmp_path / "cge", "SSSF")  # SR 75, label "CGE (B=1.2, E_min=4)"
    return "f6", "f18", "cge"


def out_of(capsys, *args, code=0):
    capsys.readouterr()
    assert main(["metrics", *args]) == code
    return capsys.readouterr()


def test_md_puts_each_run_under_its_paper_row(runs, capsys):
    out = out_of(capsys, *runs, "--compare", "cge-ablation", "--format", "md").out
    lines = out.splitlines()
    assert lines[0] == "**Paper: Execution strategy comparison (tab:cge_ablation) and our runs**"
    table = lines[2:lines.index("", 2)]
    assert len(table) == 2 + 6 * 2 + 3  # header, rule, two benchmarks per paper row, our three runs
    assert table[0] == "| Execution strategy | source | bench | NE | OS | SR | SPL | nDTW |"
    assert table[2] == "| Fixed: 1 action | paper | R2R-CE | 4.42 | 68.2 | 64.6 | 60.5 | – |"
    i = table.index("| Fixed: 6 actions | paper | R2R-CE | 4.43 | 70.8 | 64.2 | 58.7 | – |")
    assert table[i + 1] == "| Fixed: 6 actions | paper | RxR-CE | 4.25 | – | 65.4 | 54.2 | 69.0 |"
    assert table[i + 2] == "| f6 | ours | Synthetic | 2.00 | 50.0 | 50.0 | 50.0 | 100.0 |"
    j = table.index("| Fixed: 18 actions | paper | RxR-CE | 5.64 | – | 54.9 | 43.4 | 59.8 |")
    assert table[j + 1] == "| f18 | ours | Synthetic | 3.00 | 25.0 | 25.0 | 25.0 | 100.0 |"
    assert table[-2:] == ["| CGE (Ours) | paper | RxR-CE | 4.06 | – | 66.5 | 56.4 | 70.8 |",
                          "| cge | ours | Synthetic | 1.00 | 75.0 | 75.0 | 75.0 | 100.0 |"]  # no row of its label
    assert "**95% bootstrap intervals" in out  # the intervals follow


def test_rows_chosen_with_row(runs, capsys):
    out = out_of(capsys, "cge", "f18", "--compare", "cge-ablation", "--row", "cge", "--row", "Fixed: 18 actions",
                 "--format", "md", "--no-ci").out
    rows = [ln.split(" | ")[0].lstrip("| ") for ln in out.splitlines() if ln.startswith("| ")][1:]
    assert rows == ["Fixed: 18 actions", "Fixed: 18 actions", "f18", "CGE (Ours)", "CGE (Ours)", "cge"]


def test_json_csv_latex_table(runs, capsys):
    obj = json.loads(out_of(capsys, "cge", "--compare", "main", "--row", "panovln", "--format", "json").out)
    assert list(obj) == ["runs", "bootstrap", "compare"] and obj["runs"][0]["SR"] == 75.0
    c = obj["compare"]
    assert (c["table"], c["source"], c["columns"]) == ("main", "tab:simulation_main", ["NE", "OS", "SR", "SPL",
                                                                                       "nDTW"])
    assert c["rows"][0] == {"source": "paper", "row": "panovln", "label": "PanoVLN (Ours)", "bench": "r2r",
                            "NE": 2.83, "OS": 83.1, "SR": 77.3, "SPL": 70.6, "nDTW": None}
    assert c["rows"][1]["nDTW"] == 73.3 and c["rows"][1]["OS"] is None
    ours = c["rows"][2]
    assert (ours["source"], ours["run"], ours["paper_row"], ours["bench"], ours["SR"]) == (
        "ours", "cge", "panovln", "synthetic", 75.0)
    block = out_of(capsys, "cge", "--compare", "main", "--row", "panovln", "--format", "csv").out.split("\n\n")[0]
    got = list(csv.reader(io.StringIO(block)))
    assert got[0] == ["Method", "source", "bench", "NE", "OS", "SR", "SPL", "nDTW"]
    assert got[1] == ["PanoVLN (Ours)", "paper", "R2R Val-Unseen", "2.83", "83.1", "77.3", "70.6", ""]
    assert got[3] == ["cge", "ours", "Synthetic", "1.0", "75.0", "75.0", "75.0", "100.0"]
    tex = out_of(capsys, "cge", "--compare", "main", "--row", "panovln", "--format", "latex").out
    assert "% Paper: Simulation benchmark comparison (tab:simulation_main) and our runs" in tex
    assert r"Method & source & bench & NE$\downarrow$ & OS$\uparrow$" in tex
    assert r"PanoVLN (Ours) & paper & RxR Val-Unseen & 2.85 & -- & 78.0 & 65.9 & 73.3 \\" in tex
    shown = out_of(capsys, "cge", "--compare", "main", "--row", "panovln").out
    assert "PanoVLN (Ours)" in shown and "77.3" in shown and "Paper: Simulation benchmark comparison" in shown


def test_out_writes_the_comparison(runs, capsys, tmp_path):
    out_of(capsys, "f6", "--compare", "cge-ablation", "--format", "csv", "--out", str(tmp_path / "o"))
    assert "Fixed: 6 actions,paper,R2R-CE,4.43,70.8,64.2,58.7," in (tmp_path / "o" / "metrics.csv").read_text()


def test_realworld_trials_against_the_efficiency_table(tmp_path, capsys):
    ev = [{"t": 0.0, "event": "start"}, {"t": 0.0, "event": "pose", "position": [0, 0, 0]},
          {"t": 0.0, "event": "request", "call": 0}, {"t": 1.0, "event": "response", "call": 0, "latency_s": 0.7},
          {"t": 1.0, "event": "motion_start"}, {"t": 5.0, "event": "motion_end"},
          {"t": 5.0, "event": "pose", "position": [1, 0, 0]}, {"t": 10.0, "event": "end", "reason": "stop"}]
    p = tmp_path / "trial.jsonl"
    p.write_text("".join(json.dumps(e) + "\n" for e in ev))
    obj = json.loads(out_of(capsys, "--realworld", str(p), "--compare", "realworld-efficiency", "--row", "panovln",
                            "--format", "json").out)
    assert list(obj) == ["trials", "mean", "compare"]
    paper, ours = obj["compare"]["rows"]
    assert (paper["Time"], paper["Speed"], paper["Calls"]) == (86.4, 25.7, 7.4)
    assert (ours["label"], ours["Time"], ours["Speed"], ours["Calls"]) == ("our trials (mean of 1)", 10.0, 10.0, 1)
    md = out_of(capsys, "--realworld", str(p), "--compare", "realworld-efficiency", "--format", "md").out
    assert "| JanusVLN | paper | 412.9 | 5.3 | 39.2 | 95.3 | 101.7 | 1.32 |" in md and "| mean |" in md
    assert "Real-world execution efficiency" in out_of(capsys, "--realworld", str(p), "--compare",
                                                       "realworld-efficiency").out


@pytest.mark.parametrize("args, message", [
    (["--compare", "mian"], "no paper table 'mian'"),
    (["--compare", "cge-ablation", "--row", "fixed-3"], "paper table 'cge-ablation' has no row 'fixed-3'"),
    (["--compare", "cge-ablation", "--row", "cge", "--row", "fixed-1"], "2 --row for 1 run(s)"),
    (["--row", "cge"], "--row names the paper row of a RUN: use it with --compare TABLE"),
    (["--compare", "data-scale"], "is a figure whose values the paper does not print"),
    (["--compare", "realworld-efficiency"], "our rows have none of the columns of paper table"),
])
def test_bad_input_exits_2_naming_the_problem(runs, capsys, args, message):
    err = out_of(capsys, "cge", *args, code=2).err
    assert message in err
    if "mian" in args:  # the error lists the tables
        assert "main" in err and "cge-ablation" in err and "realworld-efficiency" in err
    if "fixed-3" in args:  # ... and the rows
        assert "fixed-6 (Fixed: 6 actions)" in err

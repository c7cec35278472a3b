"""Our rows next to a paper table: the lines, their order, and the errors (metrics/compare.py)."""

from __future__ import annotations

import pytest

from panovln_cli.errors import ConfigError
from panovln_cli.metrics.compare import OurRow, compare
from panovln_cli.metrics.paper import load_table

VALUES = {"NE": 7.5, "OS": 40.0, "SR": 25.0, "SPL": 20.0, "nDTW": 50.0, "SDTW": 18.0, "PL": 8.0}


def ours(name, label="CGE (B=1.2, E_min=4)", bench="synthetic", **values):
    return OurRow(name, f"runs/{name}", bench, label, {**VALUES, **values})


def keyed(c):
    return [(ln["source"], ln["row"], ln["bench"]) for ln in c.lines]


def test_every_row_with_runs_under_the_row_of_their_label():
    t = load_table("cge-ablation")
    c = compare(t, [ours("f6", "Fixed: 6 actions", SR=30.0), ours("cge")])
    assert c.metrics == ["NE", "OS", "SR", "SPL", "nDTW"]  # the paper's columns we have (no SDTW, PL)
    k = keyed(c)
    assert k[:5] == [("paper", "fixed-1", "r2r"), ("paper", "fixed-1", "rxr"), ("paper", "fixed-6", "r2r"),
                     ("paper", "fixed-6", "rxr"), ("ours", "f6", "synthetic")]
    assert k[-1] == ("ours", "cge", "synthetic")  # "CGE (Ours)" is not its label: after the table
    assert len(k) == 2 * 6 + 2
    f6 = c.lines[4]
    assert f6["paper_row"] == "fixed-6" and f6["SR"] == 30.0 and f6["run"] == "runs/f6"
    rxr = c.lines[3]
    assert (rxr["NE"], rxr["OS"], rxr["SR"], rxr["nDTW"], rxr["bench_title"]) == (4.25, None, 65.4, 69.0, "RxR-CE")


def test_rows_named_by_id_or_label_show_only_those():
    t = load_table("main")
    c = compare(t, [ours("a"), ours("b")], ["PanoVLN (Ours)", "cma-waypoint"])
    assert [ln["row"] for ln in c.lines] == ["cma-waypoint", "cma-waypoint", "b", "panovln", "panovln", "a"]
    g = c.grid()
    assert g.label_header == "Method" and g.columns == ["source", "bench", "NE", "OS", "SR", "SPL", "nDTW"]
    assert g.rows[3] == ["PanoVLN (Ours)", "paper", "R2R Val-Unseen", 2.83, 83.1, 77.3, 70.6, None]
    assert g.rows[5] == ["a", "ours", "Synthetic", 7.5, 40.0, 25.0, 20.0, 50.0]
    j = c.to_json()
    assert j["table"] == "main" and j["source"] == "tab:simulation_main" and "bench_title" not in j["rows"][0]


def test_a_table_without_benchmarks_has_no_bench_column():
    c = compare(load_table("sampling"), [ours("mine")], ["decision"])
    assert c.grid().columns == ["source", "NE", "OS", "SR", "SPL"]
    assert c.grid().rows == [["Ours", "paper", 4.40, 69.9, 62.8, 57.2], ["mine", "ours", 7.5, 40.0, 25.0, 20.0]]


def test_trials_against_the_realworld_table():
    t = load_table("realworld-efficiency")
    trials = OurRow("our trials (mean of 2)", "a.jsonl, b.jsonl", None, "",
                    {"Time": 80.0, "Speed": 20.0, "Wait": 10.0, "Pauses": 3.0, "Calls": 6.0, "Latency": 0.9})
    c = compare(t, [trials], ["panovln"])
    assert c.grid().rows == [["PanoVLN (Ours)", "paper", 86.4, 25.7, 13.6, 5.4, 7.4, 1.08],
                             ["our trials (mean of 2)", "ours", 80.0, 20.0, 10.0, 3.0, 6.0, 0.9]]


def test_errors():
    with pytest.raises(ConfigError, match="figure whose values the paper does not print") as e:
        compare(load_table("data-scale"), [ours("a")])
    assert e.value.exit_code == 2 and "cge-ablation" in e.value.fix and "data-scale" not in e.value.fix
    with pytest.raises(ConfigError, match="none of the columns of paper table 'realworld-efficiency'"):
        compare(load_table("realworld-efficiency"), [ours("a")])
    with pytest.raises(ConfigError, match="2 --row for 1 run"):
        compare(load_table("main"), [ours("a")], ["panovln", "cma"])
    with pytest.raises(ConfigError, match="has no row 'fixed-3'"):
        compare(load_table("cge-ablation"), [ours("a")], ["fixed-3"])

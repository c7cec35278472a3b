"""The metrics logic the CLI used to hold: the DTW choice and the real-world display cells."""

from __future__ import annotations

import pytest

from panovln_cli.config import load_config
from panovln_cli.metrics import tables
from panovln_cli.metrics.recompute import dtw_choice


@pytest.mark.parametrize("ref, sets, flag, expected", [
    (None, [], None, None),  # nothing chosen: each run's own eval.dtw
    (None, [], "fastdtw", "fastdtw"),  # --dtw wins
    (None, ["eval.dtw=fastdtw"], None, "fastdtw"),
    (None, [" eval.dtw = fastdtw"], None, "fastdtw"),
    (None, ["eval.dtw=fastdtw"], "exact", "exact"),
    (None, ["eval.success_distance_m=2.0"], None, None),  # another key: not a DTW choice
    ("base/cpu", [], None, "exact"),  # a preset chose (its, or the default) eval.dtw
])
def test_dtw_choice(ref, sets, flag, expected):
    assert dtw_choice(load_config(ref, sets), flag) == expected


def test_trial_display_rows_and_grids():
    from panovln_cli.metrics.realworld import SettingResult

    g = tables.Grid(["Time", "Calls", "Latency"], [["t1", 12.5, 3.0, None], ["mean", 12.5, 3.0, None]], None,
                    "trial")
    header, cells = tables.trial_display_rows(g)
    assert header == ["trial", "Time", "Calls", "Latency"]
    assert cells[0][0] == "t1" and cells[0][2] == "3" and cells[0][3] == "–"
    assert tables.fmt_trial("Pauses", 2.0) == "2" and tables.fmt_trial("SR", None) == "–"
    unjudged = [SettingResult("Hallway", 2, None, None)]
    assert [x.label_header for x in tables.trial_grids([], unjudged)] == ["trial"]
    judged = [SettingResult("Hallway", 2, 50.0, 1.2)]
    grids = tables.trial_grids([], judged)
    assert [tables.TRIAL_TITLES[x.label_header] for x in grids] == ["Real-world execution", "Per setting (operator)"]

"""Navigation metrics pinned on hand-made traces (DESIGN §4.3)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from panovln_cli.config.sections.eval import SUCCESS_DISTANCE_M
from panovln_cli.fileio import dumps
from panovln_cli.metrics.nav import (
    SUMMARY_KEYS,
    compare_metrics,
    dedup_consecutive,
    dtw_exact,
    dtw_fast,
    episode_metrics,
    metrics_of_record,
    ndtw,
    path_length,
    summarize,
)


def line(n, step=1.0):
    return [[i * step, 0.0, 0.0] for i in range(n)]


def test_success_distance_constant():
    assert SUCCESS_DISTANCE_M == 3.0


def test_never_stops_is_not_success_but_oracle_success():
    pos = line(6)  # 0..5 m along x; goal at x=5
    geo = [5.0 - p[0] for p in pos]
    m = episode_metrics(pos, geo, pos, stop_called=False)
    assert m["ne"] == 0.0 and m["os"] is True
    assert m["success"] is False and m["spl"] == 0.0 and m["sdtw"] == 0.0


def test_stop_at_2_99_is_success_and_3_0_is_not():
    pos = [[0, 0, 0], [1, 0, 0]]
    ok = episode_metrics(pos, [3.99, 2.99], pos, stop_called=True)
    assert ok["success"] is True and ok["os"] is True
    assert ok["spl"] == pytest.approx(3.99 / max(3.99, 1.0))
    edge = episode_metrics(pos, [4.0, 3.0], pos, stop_called=True)
    assert edge["success"] is False and edge["os"] is False and edge["spl"] == 0.0
    assert edge["ne"] == 3.0


def test_spl_uses_max_of_d0_and_path_length():
    pos = [[0, 0, 0], [0, 0, -2], [0, 0, 0], [0, 0, -4]]  # revisits: 2 + 2 + 4 = 8 m
    m = episode_metrics(pos, [4.0, 2.0, 4.0, 0.0], None, True)
    assert m["path_length"] == pytest.approx(8.0)
    assert m["spl"] == pytest.approx(0.5)
    assert m["ndtw"] is None and m["sdtw"] is None  # no reference path


def test_revisits_count_in_path_length_and_ndtw():
    ref = line(5)
    there_and_back = line(5) + line(5)[::-1] + line(5)
    m = episode_metrics(there_and_back, [4 - p[0] for p in there_and_back], ref, True)
    assert m["path_length"] == pytest.approx(12.0)
    assert m["ndtw"] < 1.0
    direct = episode_metrics(ref, [4 - p[0] for p in ref], ref, True)
    assert direct["ndtw"] == pytest.approx(1.0) and direct["spl"] == pytest.approx(1.0)


def test_inf_distance_counted_invalid_not_nan():
    pos = line(3)
    bad = episode_metrics(pos, [5.0, math.inf, math.inf], pos, True)
    assert bad["ne"] == math.inf and bad["success"] is False and bad["spl"] == 0.0
    good = episode_metrics(pos, [2.0, 1.0, 0.0], pos, True)
    s = summarize([bad, good], "run")
    assert s.episodes == 2 and s.invalid == 1
    assert pytest.approx(0.0) == s.NE  # mean over the finite values only
    assert pytest.approx(50.0) == s.SR and pytest.approx(50.0) == s.OS
    assert all(v is None or math.isfinite(v) for k, v in s.to_json().items() if k != "run")


def test_nan_distance_is_treated_as_unreachable():
    m = episode_metrics(line(2), [1.0, float("nan")], None, True)
    assert m["ne"] == math.inf and m["success"] is False


def test_spl_limits():
    assert episode_metrics([[0, 0, 0]], [0.0], None, True)["spl"] == 1.0  # start on goal, no motion
    pos = line(2)
    assert episode_metrics(pos, [math.inf, 1.0], None, True)["spl"] == 1.0


def test_duplicate_positions_do_not_change_ndtw():
    ref = line(4)
    dup = [ref[0], ref[0], ref[1], ref[1], ref[1], ref[2], ref[3], ref[3]]
    assert dedup_consecutive(dup).tolist() == ref
    assert ndtw(dup, ref) == pytest.approx(1.0)
    off = [[p[0], 0.0, 1.0] for p in ref]  # 1 m to the side all along
    off_dup = [off[0]] * 5 + off[1:]
    expected = math.exp(-4.0 / (4 * 3.0))
    assert ndtw(off, ref) == pytest.approx(expected)
    assert ndtw(off_dup, ref) == pytest.approx(expected)


def test_exact_dtw_matches_dtw_python_symmetric1():
    dtw = pytest.importorskip("dtw")
    rng = np.random.default_rng(7)
    for _ in range(20):
        a = rng.normal(size=(int(rng.integers(1, 120)), 3)).cumsum(0)
        b = rng.normal(size=(int(rng.integers(1, 40)), 3)).cumsum(0)
        ref = dtw.dtw(a, b, dist_method="euclidean", step_pattern="symmetric1").distance
        assert dtw_exact(a, b) == pytest.approx(ref, abs=1e-9, rel=0)


def test_fastdtw_option_never_below_exact():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(80, 3)).cumsum(0)
    b = rng.normal(size=(30, 3)).cumsum(0)
    assert dtw_fast(a, b) >= dtw_exact(a, b) - 1e-9
    m = episode_metrics(a, [1.0] * len(a), b, True, dtw="fastdtw")
    assert 0 <= m["ndtw"] <= 1


def test_path_length_and_counts():
    assert path_length([]) == 0.0 and path_length([[1, 2, 3]]) == 0.0
    plans = [{"executed": 4}, {"executed": 2}]
    m = episode_metrics(line(7), [1.0] * 7, None, True, actions=[1] * 5 + [0], plans=plans)
    assert m["steps"] == 6 and m["calls"] == 2 and m["mean_executed"] == 3.0
    s = summarize([m])
    assert s.executed_per_call == 3.0 and s.steps == 6 and s.calls == 2


def test_summary_keys_are_design_4_5():
    s = summarize([episode_metrics(line(2), [1.0, 0.5], line(2), True)], "runs/x")
    assert tuple(s.to_json()) == SUMMARY_KEYS
    assert SUMMARY_KEYS == ("run", "episodes", "invalid", "NE", "OS", "SR", "SPL", "nDTW", "SDTW", "PL",
                            "steps", "calls")
    assert s.SR == 100.0 and s.nDTW == pytest.approx(100.0)


def test_empty_summary():
    s = summarize([], "r")
    assert s.episodes == 0 and s.SR is None and s.NE is None


def test_record_roundtrip_with_infinity_and_compare():
    pos = line(3)
    rec = {"positions": pos, "geodesic_to_goal": [5.0, math.inf, math.inf], "reference_locations": pos,
           "stop_called": True, "actions": [1, 0], "plans": [{"executed": 2}]}
    rec.update(episode_metrics(pos, rec["geodesic_to_goal"], pos, True, actions=rec["actions"], plans=rec["plans"]))
    text = dumps(rec)
    assert "Infinity" in text
    back = json.loads(text)
    again = metrics_of_record(back)
    assert again["ne"] == math.inf
    assert compare_metrics(back, again) == []
    back["spl"] = 0.5
    assert compare_metrics(back, again) and "spl" in compare_metrics(back, again)[0]


def test_geodesic_length_must_match_positions():
    with pytest.raises(ValueError):
        episode_metrics(line(3), [1.0, 2.0], None, True)

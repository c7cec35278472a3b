"""Real-world trial metrics on a hand-made trial log (DESIGN §4.4)."""

from __future__ import annotations

import json

import pytest

from panovln_cli.errors import DataError
from panovln_cli.metrics.realworld import (
    PAUSE_THRESHOLD_S,
    load_trial,
    mean_of,
    per_setting,
    realworld_json,
    trial_metrics,
)
from panovln_cli.trial_log import stationary_intervals

# 20 s trial: call 0 waits 1.5 s, moves 2 m in 4 s; call 1 waits 0.5 s (no pause > 1 s after the
# previous motion? 6.0 -> 6.8 = 0.8 s stationary), moves 1 m; then stands 2 s still before end.
EVENTS = [
    {"t": 0.0, "event": "start", "setting": "Hallway", "instruction": "go to the door"},
    {"t": 0.0, "event": "pose", "position": [0, 0, 0], "yaw": 0.0},
    {"t": 0.0, "event": "request", "call": 0},
    {"t": 1.5, "event": "response", "call": 0, "latency_s": 1.0, "executed": 8},
    {"t": 2.0, "event": "motion_start"},
    {"t": 4.0, "event": "pose", "position": [1, 0, 0], "yaw": 0.0},
    {"t": 6.0, "event": "motion_end"},
    {"t": 6.0, "event": "pose", "position": [2, 0, 0], "yaw": 0.0},
    {"t": 6.1, "event": "request", "call": 1},
    {"t": 6.6, "event": "response", "call": 1, "latency_s": 0.4, "executed": 4},
    {"t": 6.8, "event": "motion_start"},
    {"t": 18.0, "event": "motion_end"},
    {"t": 18.0, "event": "pose", "position": [2, 0, -1], "yaw": 0.0},
    {"t": 20.0, "event": "end", "reason": "stop", "success": True, "ne": 1.2},
]


def test_pause_threshold_is_one_second():
    assert PAUSE_THRESHOLD_S == 1.0


def test_hand_made_trial():
    m = trial_metrics(EVENTS, "t1")
    assert m.Time == pytest.approx(20.0)
    assert m.Speed == pytest.approx(100 * 3.0 / 20.0)  # 3 m in 20 s = 15 cm/s
    assert m.Wait == pytest.approx(100 * (1.5 + 0.5) / 20.0)
    # stationary: 0->2 (2 s, pause), 6->6.8 (0.8 s, none), 18->20 (2 s, pause)
    assert m.Pauses == 2
    assert m.Calls == 2
    assert m.Latency == pytest.approx(0.7)
    assert m.setting == "Hallway" and m.success is True and m.ne == 1.2


def test_long_pause_counted_once_even_with_events_inside():
    ev = [{"t": 0.0, "event": "start"},
          {"t": 0.1, "event": "request", "call": 0}, {"t": 1.0, "event": "response", "call": 0, "latency_s": 0.5},
          {"t": 2.0, "event": "request", "call": 1}, {"t": 4.0, "event": "response", "call": 1, "latency_s": 1.5},
          {"t": 5.0, "event": "end", "reason": "timeout"}]
    m = trial_metrics(ev)
    assert m.Pauses == 1  # one continuous 5 s stationary interval, counted once
    assert m.Calls == 2 and m.Wait == pytest.approx(100 * 2.9 / 5.0)
    assert m.Speed == 0.0


def test_stationary_intervals_overlapping_and_open_motion():
    assert stationary_intervals(0, 10, [(1, 3), (2, 5), (7, 12)]) == [1, 2]
    ev = [{"t": 0.0, "event": "start"}, {"t": 0.5, "event": "motion_start"}, {"t": 9.0, "event": "end"}]
    assert trial_metrics(ev).Pauses == 0  # motion never ended: moving until the end


def test_missing_end_warns_and_uses_last_event():
    m = trial_metrics(EVENTS[:-1])
    assert m.Time == pytest.approx(18.0) and m.warnings


def test_bad_logs_are_data_errors(tmp_path):
    with pytest.raises(DataError):
        trial_metrics([{"t": 1.0, "event": "request"}])
    with pytest.raises(DataError):
        trial_metrics([{"event": "start"}, {"t": 1, "event": "end"}])
    with pytest.raises(DataError):
        trial_metrics([{"t": 0, "event": "start"}, {"t": 0, "event": "end"}])
    empty = tmp_path / "e.jsonl"
    empty.write_text("")
    with pytest.raises(DataError):
        load_trial(empty)


def test_file_mean_settings_and_json(tmp_path):
    p1 = tmp_path / "a.jsonl"
    p1.write_text("".join(json.dumps(e) + "\n" for e in EVENTS))
    ev2 = [dict(e) for e in EVENTS]
    ev2[0]["setting"] = "Office"
    ev2[-1] = {"t": 10.0, "event": "end", "reason": "stop", "success": False, "ne": 4.0}
    ev2 = [e for e in ev2 if e["t"] <= 10.0]
    p2 = tmp_path / "b.jsonl"
    p2.write_text("".join(json.dumps(e) + "\n" for e in ev2))
    trials = [load_trial(p1), load_trial(p2)]
    mean = mean_of(trials)
    assert mean["Time"] == pytest.approx(15.0)
    assert mean["Calls"] == pytest.approx(2.0)
    out = realworld_json(trials)
    assert set(out) == {"trials", "mean"}
    assert list(out["trials"][0]) == ["trial", "Time", "Speed", "Wait", "Pauses", "Calls", "Latency"]
    assert set(out["mean"]) == {"Time", "Speed", "Wait", "Pauses", "Calls", "Latency"}
    settings = {s.setting: s for s in per_setting(trials)}
    assert settings["Hallway"].SR == 100.0 and settings["Office"].SR == 0.0
    assert settings["Office"].NE == 4.0

"""trial_log.py: the one reader of TRIAL.jsonl gives the metrics and the replay the same timeline."""

from __future__ import annotations

import pytest

from panovln_cli.errors import DataError
from panovln_cli.metrics.realworld import timeline_metrics, trial_metrics
from panovln_cli.trial_log import TrialLog, parse_trial, read_trial

EVENTS = [
    {"t": 0.0, "event": "start", "setting": "Hallway"},
    {"t": 0.1, "event": "request", "call": 0},
    {"t": 1.6, "event": "response", "call": 0, "latency_s": 1.0, "executed": 8},
    {"t": 1.7, "event": "motion_start"},
    {"t": 1.7, "event": "pose", "position": [0, 0, 0], "yaw": 0.0},
    {"t": 5.7, "event": "pose", "position": [2, 0, 0], "yaw": 0.0},
    {"t": 5.7, "event": "motion_end"},
    {"t": 5.8, "event": "request", "call": 1},
    {"t": 10.0, "event": "end", "reason": "stop", "success": True, "ne": 1.2},
]


def test_written_log_reads_back_into_one_timeline(tmp_path):
    clock = iter(float(ev["t"]) for ev in EVENTS)
    log = TrialLog(tmp_path / "TRIAL.jsonl", clock=lambda: next(clock))
    for ev in EVENTS:
        log.write(ev["event"], **{k: v for k, v in ev.items() if k not in ("t", "event")})
    log.close()
    events = read_trial(tmp_path / "TRIAL.jsonl")
    tl = parse_trial(events, "t")
    assert tl.calls == [(0, 0.1, 1.6, 1.0, 8), (1, 5.8, None, None, None)]
    assert tl.motions == [(1.7, 5.7)] and tl.gaps == [(0.0, 1.7), (5.7, 10.0)]
    assert tl.poses.shape == (2, 3) and tl.end["reason"] == "stop"
    m = timeline_metrics(tl, "t")
    assert m == trial_metrics(events, "t")
    assert (m.Calls, m.Pauses, m.Time, round(m.Speed, 6)) == (2, 2, 10.0, 20.0)


def test_reader_errors(tmp_path):
    with pytest.raises(DataError, match="not found"):
        read_trial(tmp_path / "none.jsonl")
    (tmp_path / "empty.jsonl").write_text("")
    with pytest.raises(DataError, match="empty"):
        read_trial(tmp_path / "empty.jsonl")
    with pytest.raises(DataError, match="non-finite"):
        parse_trial([{"t": float("nan"), "event": "start"}])

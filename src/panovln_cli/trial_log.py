"""The real-world trial log ``TRIAL.jsonl`` (DESIGN §4.4), one owner: writing it and reading it.

One JSON event per line, ``t`` in seconds from the start, flushed per event; :class:`TrialLog` is
safe to write from the motion thread and the request thread at once. :func:`parse_trial` turns the
events into a :class:`TrialTimeline` (policy calls, motion segments, the stationary gaps between
them, odometry) from which ``metrics/realworld.py`` computes Time/Speed/Wait/Pauses/Calls/Latency
and ``replay/trial.py`` draws the trial figure.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import DataError
from .fileio import JsonlAppender, read_jsonl

EVENTS = ("start", "request", "response", "motion_start", "motion_end", "pose", "end")
END_REASONS = ("stop", "timeout", "max_calls", "abort")


class TrialLog:
    def __init__(self, path: str | Path, *, clock: Any = time.monotonic):
        self.path = Path(path)
        self._out = JsonlAppender(self.path)
        self._lock = threading.Lock()
        self._clock = clock
        self._t0: float | None = None
        self.events: list[dict] = []

    def now(self) -> float:
        return 0.0 if self._t0 is None else self._clock() - self._t0

    def write(self, event: str, **fields: Any) -> dict:
        if event not in EVENTS:
            raise ValueError(f"unknown trial event {event!r}")
        with self._lock:
            now = self._clock()
            if self._t0 is None:
                self._t0 = now
            rec = {"t": round(now - self._t0, 6), "event": event,
                   **{k: v for k, v in fields.items() if v is not None}}
            self._out.write(rec)
            self.events.append(rec)
            return rec

    def pose(self, position: Sequence[float], yaw: float) -> dict:
        return self.write("pose", position=[round(float(x), 6) for x in np.asarray(position).ravel()[:3]],
                          yaw=round(float(yaw), 6))

    def close(self) -> None:
        self._out.close()


# ------------------------------------------------------------------------------------ reading
@dataclass
class TrialTimeline:
    """A trial's events, structured. ``requests``/``responses`` are in file order, keyed by their
    ``call`` (else their rank among requests / responses); ``calls`` pairs each request with the
    first response of its key: (call, t_request, t_response, latency_s, executed)."""

    t0: float
    t1: float
    start: dict = field(default_factory=dict)
    end: dict = field(default_factory=dict)  # {} when the trial was cut off (no 'end' event)
    requests: list[tuple[Any, float]] = field(default_factory=list)
    responses: list[tuple[Any, float, float | None, int | None]] = field(default_factory=list)
    motions: list[tuple[float, float]] = field(default_factory=list)
    gaps: list[tuple[float, float]] = field(default_factory=list)  # stationary intervals
    poses: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    pose_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    yaws: np.ndarray = field(default_factory=lambda: np.zeros(0))
    frames: list[tuple[Any, float, str]] = field(default_factory=list)  # (call, t_request, image path)

    @property
    def calls(self) -> list[tuple[Any, float, float | None, float | None, int | None]]:
        first: dict[Any, tuple] = {}
        for r in self.responses:
            first.setdefault(r[0], r)
        out = []
        for k, tq in self.requests:
            r = first.get(k)
            out.append((k, tq, None, None, None) if r is None else (k, tq, r[1], r[2], r[3]))
        return out


def read_trial(path: str | Path) -> list[dict]:
    """The events of a ``TRIAL.jsonl`` (a DataError when it is missing or empty)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"trial log not found: {path}", where=str(path), fix="pass a TRIAL.jsonl file")
    events = list(read_jsonl(path))
    if not events:
        raise DataError("trial log is empty", where=str(path), fix="pass a TRIAL.jsonl written by serve-robot")
    return events


def event_time(ev: dict, where: str) -> float:
    try:
        t = float(ev["t"])
    except (KeyError, TypeError, ValueError):
        raise DataError(f"event {ev.get('event')!r} has no numeric 't'", where=where,
                        fix="every trial event needs 't' (seconds from trial start)") from None
    if not math.isfinite(t):
        raise DataError(f"event {ev.get('event')!r} has a non-finite 't'", where=where)
    return t


def stationary_gaps(t_start: float, t_end: float, motions: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """The gaps with no motion between start, the motion segments and end, as (from, to)."""
    gaps = []
    cursor = t_start
    for a, b in sorted(motions):
        a, b = max(a, t_start), min(b, t_end)
        if b < cursor:
            continue
        if a > cursor:
            gaps.append((cursor, a))
        cursor = max(cursor, b)
    if t_end > cursor:
        gaps.append((cursor, t_end))
    return gaps


def stationary_intervals(t_start: float, t_end: float, motions: Sequence[tuple[float, float]]) -> list[float]:
    """Durations of :func:`stationary_gaps`."""
    return [b - a for a, b in stationary_gaps(t_start, t_end, motions)]


def parse_trial(events: Sequence[dict], where: str = "") -> TrialTimeline:
    """The timeline of one trial from its events (in file order); DataError naming ``where``."""
    if not all(isinstance(ev, dict) and "event" in ev for ev in events):
        raise DataError("a trial line is not an event object with an 'event' key", where=where,
                        fix="each line must be a JSON object like {\"t\": 0.0, \"event\": \"start\"}")
    starts = [ev for ev in events if ev["event"] == "start"]
    if not starts:
        raise DataError("trial log has no 'start' event", where=where,
                        fix="the first event of a trial is {\"t\": 0, \"event\": \"start\"} "
                            "(a TRIAL.jsonl written by 'panovln serve-robot', DESIGN §4.4)")
    t0 = event_time(starts[0], where)
    ends = [ev for ev in events if ev["event"] == "end"]
    t1 = event_time(ends[-1], where) if ends else max(event_time(ev, where) for ev in events)
    tl = TrialTimeline(t0, t1, start=starts[0], end=ends[-1] if ends else {})
    moving: float | None = None
    pts, ts, yaws = [], [], []
    for ev in events:
        kind = ev["event"]
        if kind == "request":
            k = ev.get("call", len(tl.requests))
            tl.requests.append((k, event_time(ev, where)))
            if ev.get("frame"):
                tl.frames.append((k, event_time(ev, where), str(ev["frame"])))
        elif kind == "response":
            k = ev.get("call", len({r[0] for r in tl.responses}))
            lat = ev.get("latency_s")
            tl.responses.append((k, event_time(ev, where), None if lat is None else float(lat), ev.get("executed")))
        elif kind == "motion_start" and moving is None:
            moving = event_time(ev, where)
        elif kind == "motion_end" and moving is not None:
            tl.motions.append((moving, event_time(ev, where)))
            moving = None
        elif kind == "pose":
            p = ev.get("position")
            if not isinstance(p, (list, tuple)) or len(p) != 3:
                raise DataError("a 'pose' event needs 'position': [x, y, z]", where=where)
            pts.append([float(v) for v in p])
            ts.append(event_time(ev, where))
            yaws.append(float(ev.get("yaw", math.nan)))
    if moving is not None:  # an unterminated motion runs until the end
        tl.motions.append((moving, t1))
    tl.gaps = stationary_gaps(t0, t1, tl.motions)
    tl.poses = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
    tl.pose_t = np.asarray(ts, dtype=np.float64)
    tl.yaws = np.asarray(yaws, dtype=np.float64)
    return tl

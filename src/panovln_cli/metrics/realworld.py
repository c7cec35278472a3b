"""Real-world execution metrics from robot trial logs (DESIGN §4.4, Appendix "Real-world execution
metrics").

Per trial: ``Time = t(end) − t(start)``; ``Speed = 100·L/T`` cm/s with ``L`` the summed Euclidean
distance between consecutive ``pose`` events; ``Wait = 100·Σ(t(response) − t(request))/T`` %;
``Pauses`` = stationary intervals longer than 1 s, each continuous interval counted once (the
gaps with no motion between ``start``, the ``motion_start``/``motion_end`` segments and ``end``);
``Calls`` = number of requests; ``Latency`` = mean server ``latency_s`` over the responses.
Tables average the per-trial values; SR and NE per setting come from the operator's
``success``/``ne`` on the ``end`` event.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import DataError
from ..trial_log import TrialTimeline, parse_trial, read_trial

PAUSE_THRESHOLD_S = 1.0  # Appendix: "stationary intervals lasting longer than 1 s"
TRIAL_KEYS = ("Time", "Speed", "Wait", "Pauses", "Calls", "Latency")


@dataclass
class TrialMetrics:
    trial: str
    Time: float
    Speed: float
    Wait: float
    Pauses: int
    Calls: int
    Latency: float | None  # None when the trial made no call
    setting: str | None = None
    instruction: str | None = None
    reason: str | None = None
    success: bool | None = None
    ne: float | None = None
    distance_m: float = 0.0
    warnings: list[str] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {"trial": self.trial, **{k: getattr(self, k) for k in TRIAL_KEYS}}


def trial_metrics(events: Sequence[dict], name: str = "", *,
                  pause_threshold_s: float = PAUSE_THRESHOLD_S) -> TrialMetrics:
    """Compute the six metrics of one trial from its events (in file order)."""
    return timeline_metrics(parse_trial(events, name), name, pause_threshold_s=pause_threshold_s)


def timeline_metrics(tl: TrialTimeline, name: str = "", *,
                     pause_threshold_s: float = PAUSE_THRESHOLD_S) -> TrialMetrics:
    """The six metrics of one parsed trial (``trial_log.parse_trial``)."""
    warnings: list[str] = []
    if not tl.end:
        warnings.append("no 'end' event: the trial was cut off; Time runs to its last event")
    t1 = tl.t1
    total = t1 - tl.t0
    if total <= 0:
        raise DataError(f"trial duration is {total:g} s (end must come after start)", where=name)

    # policy calls: request -> response by call index (a call without response waits until end)
    requests: dict[Any, float] = {}
    responses: dict[Any, float] = {}
    for k, tq in tl.requests:
        requests.setdefault(k, tq)
    for k, tr, _, _ in tl.responses:
        responses.setdefault(k, tr)
    latencies = [lat for _, _, lat, _ in tl.responses if lat is not None]
    wait = 0.0
    for k, tq in requests.items():
        tr = responses.get(k)
        if tr is None:
            warnings.append(f"call {k} has no response: waiting counted until the end")
            tr = t1
        wait += max(0.0, min(tr, t1) - tq)

    pauses = sum(1 for a, b in tl.gaps if b - a > pause_threshold_s)
    dist = 0.0  # travelled distance from poses
    for i in range(1, len(tl.poses)):
        dist += math.dist(tl.poses[i - 1].tolist(), tl.poses[i].tolist())

    start, end = tl.start, tl.end
    ne = end.get("ne")
    return TrialMetrics(
        trial=name, Time=total, Speed=100.0 * dist / total, Wait=100.0 * wait / total, Pauses=pauses,
        Calls=len(tl.requests), Latency=(sum(latencies) / len(latencies)) if latencies else None,
        setting=start.get("setting"), instruction=start.get("instruction"), reason=end.get("reason"),
        success=(bool(end["success"]) if end.get("success") is not None else None),
        ne=(float(ne) if ne is not None else None), distance_m=dist, warnings=warnings,
    )


def load_trial(path: str | Path) -> TrialMetrics:
    return trial_metrics(read_trial(path), str(Path(path)))


def mean_of(trials: Sequence[TrialMetrics]) -> dict[str, float | None]:
    """Arithmetic mean of each per-trial metric (Latency over the trials that made calls)."""
    out: dict[str, float | None] = {}
    for k in TRIAL_KEYS:
        vals = [float(getattr(t, k)) for t in trials if getattr(t, k) is not None]
        out[k] = (sum(vals) / len(vals)) if vals else None
    return out


@dataclass
class SettingResult:
    setting: str
    trials: int
    SR: float | None  # % over trials whose operator recorded success
    NE: float | None  # mean metres over trials with an operator NE


def per_setting(trials: Iterable[TrialMetrics]) -> list[SettingResult]:
    groups: dict[str, list[TrialMetrics]] = {}
    for t in trials:
        groups.setdefault(t.setting or "all", []).append(t)
    out = []
    for name, ts in groups.items():
        s = [t.success for t in ts if t.success is not None]
        ne = [t.ne for t in ts if t.ne is not None and math.isfinite(t.ne)]
        out.append(SettingResult(name, len(ts), (100.0 * sum(s) / len(s)) if s else None,
                                 (sum(ne) / len(ne)) if ne else None))
    return out


def realworld_json(trials: Sequence[TrialMetrics]) -> dict[str, Any]:
    """DESIGN §4.5: ``{"trials": [...], "mean": {...}}``."""
    return {"trials": [t.to_json() for t in trials], "mean": mean_of(trials)}

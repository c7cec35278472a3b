"""Navigation metrics, pinned by DESIGN §4.3 (VLN-CE definitions, success distance 3.0 m).

Per episode (from the traces of one record alone — no simulator):

* ``ne``   = last ``geodesic_to_goal``;
* ``os``   = 1 if any ``geodesic_to_goal < d_succ`` (oracle success);
* ``success`` = ``stop_called and ne < d_succ``;
* ``path_length`` = sum of Euclidean distances between consecutive ``positions``;
* ``spl``  = ``success · d0 / max(d0, path_length)`` with ``d0 = geodesic_to_goal[0]``;
  two limits are pinned where the formula is 0/0 or ∞/∞: ``d0 = path_length = 0`` gives 1·success
  and a non-finite ``d0`` gives 1·success (the limit of ``d0 / max(d0, L)``);
* ``ndtw`` = ``exp(−DTW(P, R) / (|R| · d_succ))`` with Euclidean point distance, ``P`` the
  positions with consecutive duplicates removed, ``R`` the reference locations; exact DTW by
  default (symmetric1 step, identical to dtw-python), ``fastdtw`` (radius 1, VLN-CE) as an option;
  ``None`` when the episode has no reference locations;
* ``sdtw`` = ``success · ndtw``;
* ``steps`` = executed actions (a final ``stop`` included), ``calls`` = policy calls,
  ``mean_executed`` = executed actions per call.

Summary (``summarize``): OS/SR/SPL/nDTW/SDTW are means ×100 over all episodes; NE is the mean in
metres over the finite values; episodes whose NE (or start distance) is not finite are counted in
``invalid`` — never dropped from the rates, never turned into NaN means.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..config.sections.eval import SUCCESS_DISTANCE_M
from ..rundir.records import METRIC_FIELDS

DtwMethod = Literal["exact", "fastdtw"]
FASTDTW_RADIUS = 1  # VLN-CE's default
# keys of one ``runs`` entry of DESIGN §4.5, in order (summary.json has exactly these)
SUMMARY_KEYS = ("run", "episodes", "invalid", "NE", "OS", "SR", "SPL", "nDTW", "SDTW", "PL", "steps",
                "calls")
EPISODE_METRIC_KEYS = METRIC_FIELDS  # the per-episode metrics of a record (DESIGN §4.2)


def _points(a: Any) -> np.ndarray:
    p = np.asarray(a, dtype=np.float64)
    if p.size == 0:
        return np.zeros((0, 3))
    if p.ndim != 2:
        raise ValueError(f"expected a list of points, got shape {p.shape}")
    return p


def path_length(positions: Sequence[Sequence[float]]) -> float:
    p = _points(positions)
    if len(p) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def dedup_consecutive(positions: Sequence[Sequence[float]]) -> np.ndarray:
    """Positions with consecutive exact duplicates removed (turns and blocked steps)."""
    p = _points(positions)
    if len(p) < 2:
        return p
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = np.any(p[1:] != p[:-1], axis=1)
    return p[keep]


def dtw_exact(a: Sequence[Sequence[float]], b: Sequence[Sequence[float]]) -> float:
    """Exact DTW with Euclidean cost and the symmetric1 step (matches ``dtw-python``).

    ``C[i,j] = d(i,j) + min(C[i-1,j], C[i,j-1], C[i-1,j-1])``; each row is solved in closed form
    (``C[i,j] = S[j] + min_{k≤j}(m[k] − S[k-1])`` with ``S`` the row's running cost sum and ``m``
    the best predecessor from the row above), so the work is vectorised over the longer series.
    """
    x, y = _points(a), _points(b)
    if len(x) == 0 or len(y) == 0:
        raise ValueError("DTW needs two non-empty series")
    if len(x) > len(y):  # loop over the shorter series
        x, y = y, x
    dist = np.linalg.norm(x[:, None, :] - y[None, :, :], axis=2)
    prev = np.cumsum(dist[0])
    for i in range(1, len(x)):
        d = dist[i]
        m = np.empty_like(prev)
        m[0] = prev[0]
        np.minimum(prev[1:], prev[:-1], out=m[1:])
        s = np.cumsum(d)
        prev = s + np.minimum.accumulate(m - (s - d))
    return float(prev[-1])


def dtw_fast(a: Sequence[Sequence[float]], b: Sequence[Sequence[float]], radius: int = FASTDTW_RADIUS) -> float:
    """fastdtw (approximate; what VLN-CE's nDTW uses), for parity with published numbers."""
    try:
        from fastdtw import fastdtw
    except ImportError as e:  # pragma: no cover - fastdtw is a core dependency
        from ..errors import MissingDependencyError

        raise MissingDependencyError("fastdtw", install="pip install fastdtw", purpose="--dtw fastdtw") from e
    x, y = _points(a), _points(b)
    if len(x) == 0 or len(y) == 0:
        raise ValueError("DTW needs two non-empty series")
    return float(fastdtw(x, y, radius=radius, dist=2)[0])


def dtw_distance(a: Any, b: Any, method: DtwMethod = "exact") -> float:
    if method == "exact":
        return dtw_exact(a, b)
    if method == "fastdtw":
        return dtw_fast(a, b)
    raise ValueError(f"unknown DTW method {method!r}; use 'exact' or 'fastdtw'")


def ndtw(positions: Any, reference: Any, success_distance: float = SUCCESS_DISTANCE_M,
         method: DtwMethod = "exact") -> float | None:
    """normalised DTW in [0, 1]; ``None`` when there is no reference path."""
    ref = _points(reference)
    pred = dedup_consecutive(positions)
    if len(ref) == 0 or len(pred) == 0:
        return None
    return float(math.exp(-dtw_distance(pred, ref, method) / (len(ref) * success_distance)))


def spl(success: bool, d0: float, length: float) -> float:
    if not success:
        return 0.0
    if not math.isfinite(d0):
        return 1.0  # lim d0/max(d0, L) for d0 → ∞
    denom = max(d0, length)
    return 1.0 if denom <= 0 else float(d0 / denom)


def episode_metrics(positions: Sequence[Sequence[float]], geodesic_to_goal: Sequence[float],
                    reference_locations: Sequence[Sequence[float]] | None, stop_called: bool, *,
                    actions: Sequence[int] | None = None, plans: Sequence[dict] | None = None,
                    success_distance: float = SUCCESS_DISTANCE_M, dtw: DtwMethod = "exact") -> dict[str, Any]:
    """All per-episode metrics of DESIGN §4.3 from the traces of one record."""
    geo = [_as_float(g) for g in geodesic_to_goal]
    if not geo:
        raise ValueError("geodesic_to_goal is empty (it must hold the distance after reset)")
    if len(geo) != len(positions):
        raise ValueError(f"geodesic_to_goal has {len(geo)} values for {len(positions)} positions")
    ne = geo[-1]
    success = bool(stop_called) and ne < success_distance
    pl = path_length(positions)
    nd = ndtw(positions, reference_locations if reference_locations is not None else [],
              success_distance, dtw)
    calls = len(plans) if plans is not None else 0
    steps = len(actions) if actions is not None else max(len(positions) - 1, 0)
    executed = sum(int(p.get("executed", 0)) for p in plans) if plans else 0
    return {
        "ne": ne,
        "os": bool(any(g < success_distance for g in geo)),
        "success": success,
        "spl": spl(success, geo[0], pl),
        "ndtw": nd,
        "sdtw": (float(success) * nd) if nd is not None else None,
        "path_length": pl,
        "steps": steps,
        "calls": calls,
        "mean_executed": (executed / calls) if calls else None,
    }


def metrics_of_record(record: dict, *, success_distance: float = SUCCESS_DISTANCE_M,
                      dtw: DtwMethod = "exact") -> dict[str, Any]:
    """Recompute the metrics of an ``episodes.jsonl`` record from its traces alone."""
    return episode_metrics(record["positions"], record["geodesic_to_goal"], record.get("reference_locations"),
                           bool(record.get("stop_called", False)), actions=record.get("actions"),
                           plans=record.get("plans"), success_distance=success_distance, dtw=dtw)


def _as_float(x: Any) -> float:
    if x is None:
        return math.inf
    v = float(x)
    return math.inf if math.isnan(v) else v


def _mean(values: Iterable[float]) -> float | None:
    v = list(values)
    return float(sum(v) / len(v)) if v else None


@dataclass
class RunSummary:
    """Aggregates over a run; ``to_json`` gives exactly one ``runs`` entry of DESIGN §4.5."""

    run: str
    episodes: int
    invalid: int
    NE: float | None
    OS: float | None
    SR: float | None
    SPL: float | None
    nDTW: float | None
    SDTW: float | None
    PL: float | None
    steps: float | None
    calls: float | None
    executed_per_call: float | None = None  # total executed actions / total calls
    no_reference: int = 0  # episodes without reference locations (excluded from nDTW/SDTW)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in SUMMARY_KEYS}


def summarize(metrics: Sequence[dict], run: str = "") -> RunSummary:
    """Aggregate per-episode metric dicts (as from :func:`episode_metrics`)."""
    n = len(metrics)
    finite_ne = [m["ne"] for m in metrics if math.isfinite(_as_float(m["ne"]))]
    invalid = n - len(finite_ne)
    nd = [m["ndtw"] for m in metrics if m.get("ndtw") is not None]
    sd = [m["sdtw"] for m in metrics if m.get("sdtw") is not None]

    def pct(key: str) -> float | None:
        return None if not n else 100.0 * sum(float(m[key]) for m in metrics) / n

    total_calls = sum(int(m.get("calls") or 0) for m in metrics)
    total_exec = sum((m.get("mean_executed") or 0.0) * int(m.get("calls") or 0) for m in metrics)
    return RunSummary(
        run=run, episodes=n, invalid=invalid, NE=_mean(finite_ne), OS=pct("os"), SR=pct("success"),
        SPL=pct("spl"), nDTW=None if not nd else 100.0 * _mean(nd), SDTW=None if not sd else 100.0 * _mean(sd),
        PL=_mean(m["path_length"] for m in metrics), steps=_mean(m["steps"] for m in metrics),
        calls=_mean(m["calls"] for m in metrics),
        executed_per_call=(total_exec / total_calls) if total_calls else None,
        no_reference=n - len(nd),
    )


def compare_metrics(recorded: dict, recomputed: dict, *, tol: float = 1e-6) -> list[str]:
    """Names (with values) of metrics whose run-time value disagrees with the recomputed one."""
    bad = []
    for k in EPISODE_METRIC_KEYS:
        if k not in recorded:
            continue
        a, b = recorded[k], recomputed.get(k)
        if a is None or b is None:
            if (a is None) != (b is None):
                bad.append(f"{k}: recorded {a}, recomputed {b}")
            continue
        fa, fb = _as_float(a), _as_float(b)
        if math.isinf(fa) or math.isinf(fb):
            if fa != fb:
                bad.append(f"{k}: recorded {a}, recomputed {b}")
        elif abs(fa - fb) > tol * max(1.0, abs(fb)):
            bad.append(f"{k}: recorded {a}, recomputed {b}")
    return bad

"""How a navigator behaves, beyond the paper's metrics: intervals, stopping and collisions per run.

:func:`behaviour_summary` takes a run's episode records (DESIGN §4.2) and returns SR and SPL with
95% bootstrap intervals (:func:`~.intervals.bootstrap_interval`: episodes resampled, seeded), the
stop rate, stop precision (stops within the success distance / stops called) and stop recall
(successes / episodes that came within the success distance at some point, i.e. OS), the median
collisions per episode (records from the evaluation runner carry ``collisions``), mean steps and
actions executed per policy call.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .intervals import BOOTSTRAP_SAMPLES, BOOTSTRAP_SEED, LEVEL, bootstrap_interval

__all__ = ["BOOTSTRAP_SAMPLES", "BOOTSTRAP_SEED", "LEVEL", "Behaviour", "behaviour_summary", "bootstrap_interval"]


@dataclass(frozen=True)
class Behaviour:
    episodes: int
    SR: float
    SR_lo: float
    SR_hi: float
    SPL: float
    SPL_lo: float
    SPL_hi: float
    stop_rate: float  # % of episodes where the policy called stop
    stop_precision: float  # % of stops within the success distance
    stop_recall: float  # % of episodes that came within the success distance and stopped there
    median_collisions: float | None
    steps: float
    exec_per_call: float

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def behaviour_summary(records: Sequence[dict], success_distance: float = 3.0, *,
                      samples: int = BOOTSTRAP_SAMPLES, seed: int = BOOTSTRAP_SEED) -> Behaviour:
    if not records:
        raise ValueError("no episode records")
    sr = np.array([float(bool(r["success"])) for r in records])
    spl = np.array([float(r["spl"]) for r in records])
    stopped = np.array([bool(r["stop_called"]) for r in records])
    near_end = np.array([float(r["ne"]) < success_distance for r in records])
    os_ = np.array([float(bool(r["os"])) for r in records])
    sr_lo, sr_hi = bootstrap_interval(sr, samples=samples, seed=seed)
    spl_lo, spl_hi = bootstrap_interval(spl, samples=samples, seed=seed)
    coll = [r["collisions"] for r in records if "collisions" in r]
    calls = sum(len(r.get("plans", [])) for r in records)
    steps = [len(r["actions"]) for r in records]

    def pct(num: float, den: float) -> float:
        return 100.0 * num / den if den else float("nan")

    return Behaviour(
        episodes=len(records), SR=100 * sr.mean(), SR_lo=100 * sr_lo, SR_hi=100 * sr_hi,
        SPL=100 * spl.mean(), SPL_lo=100 * spl_lo, SPL_hi=100 * spl_hi,
        stop_rate=pct(stopped.sum(), len(records)),
        stop_precision=pct((stopped & near_end).sum(), stopped.sum()),
        stop_recall=pct(sr.sum(), os_.sum()),
        median_collisions=float(np.median(coll)) if coll else None,
        steps=float(np.mean(steps)), exec_per_call=float(sum(steps) / calls) if calls else float("nan"))

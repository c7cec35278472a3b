"""How sure a run's numbers are: percentile bootstrap intervals over its episodes.

* :func:`bootstrap_interval` — the percentile bootstrap of a statistic (the mean by default) of one
  series: ``samples`` resamples of the values with replacement, drawn from ``default_rng(seed)``,
  and the ``(1 − level)/2`` and ``(1 + level)/2`` quantiles of the resampled statistics (numpy's
  default linear interpolation). The same seed gives the same interval.
* :func:`run_intervals` — that interval for OS, SR, SPL, nDTW and SDTW (×100) of one run, from its
  per-episode metrics (DESIGN §4.3). nDTW/SDTW are over the episodes with reference locations, as
  their point values are.
* :func:`paired_comparison` — run A against run B on the episode ids both hold: the mean
  difference A − B of each metric and its paired interval. Episodes are resampled jointly (one
  draw picks an episode id for both runs), which is the bootstrap of the per-episode differences.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import DataError

BOOTSTRAP_SAMPLES = 2000
BOOTSTRAP_SEED = 0
LEVEL = 0.95
INTERVAL_METRICS = ("OS", "SR", "SPL", "nDTW", "SDTW")
EPISODE_KEYS = {"OS": "os", "SR": "success", "SPL": "spl", "nDTW": "ndtw", "SDTW": "sdtw"}
METHOD = "percentile bootstrap, episodes resampled with replacement"
_CHUNK = 4_000_000  # resampled values held at once (about 32 MB of indices)

Interval = tuple[float, float]


def _resampled_means(x: np.ndarray, rng: np.random.Generator, samples: int) -> np.ndarray:
    """Means of ``samples`` resamples of ``x``, drawn in chunks (the same draws as one big call)."""
    rows = max(1, _CHUNK // x.size)
    out = np.empty(samples)
    for start in range(0, samples, rows):
        k = min(rows, samples - start)
        out[start:start + k] = x[rng.integers(0, x.size, size=(k, x.size))].mean(axis=1)
    return out


def bootstrap_interval(values: Sequence[float], *, stat: Callable[[np.ndarray], float] = np.mean,
                       samples: int = BOOTSTRAP_SAMPLES, seed: int = BOOTSTRAP_SEED,
                       level: float = LEVEL) -> tuple[float, float]:
    """Percentile bootstrap interval of ``stat`` over ``values`` (resampled with replacement);
    ``(nan, nan)`` for no values."""
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    if stat is np.mean:
        stats = _resampled_means(x, rng, samples)
    else:
        stats = np.array([stat(x[i]) for i in rng.integers(0, x.size, size=(samples, x.size))])
    lo, hi = np.quantile(stats, [(1 - level) / 2, 1 - (1 - level) / 2])
    return float(lo), float(hi)


@dataclass(frozen=True)
class Bootstrap:
    """The interval settings: resamples, seed and level (0.95: a 95% interval)."""

    samples: int = BOOTSTRAP_SAMPLES
    seed: int = BOOTSTRAP_SEED
    level: float = LEVEL

    def __post_init__(self) -> None:
        if self.samples < 1:
            raise ValueError(f"the bootstrap needs at least one resample, got {self.samples}")
        if not 0.0 < self.level < 1.0:
            raise ValueError(f"the interval level must lie in (0, 1), got {self.level}")

    def interval(self, values: Sequence[float]) -> Interval | None:
        """The interval of the mean of ``values``; ``None`` for no values."""
        if len(values) == 0:
            return None
        return bootstrap_interval(values, samples=self.samples, seed=self.seed, level=self.level)

    def to_json(self) -> dict[str, Any]:
        return {"method": METHOD, "level": self.level, "resamples": self.samples, "seed": self.seed}


def percent_values(episodes: Sequence[dict], metric: str) -> list[float]:
    """Per-episode values ×100 of ``metric`` (OS, SR, SPL, nDTW, SDTW); episodes without the value
    (nDTW/SDTW of an episode with no reference locations) are left out."""
    key = EPISODE_KEYS[metric]
    return [100.0 * float(e[key]) for e in episodes if e.get(key) is not None]


def run_intervals(episodes: Sequence[dict], boot: Bootstrap) -> dict[str, Interval | None]:
    """The interval of each of :data:`INTERVAL_METRICS` over one run's per-episode metrics."""
    return {m: boot.interval(percent_values(episodes, m)) for m in INTERVAL_METRICS}


@dataclass
class PairedComparison:
    """A − B on the episodes both runs hold (``episodes``); ``dropped_*``: episodes of one run only."""

    a: str
    b: str
    episodes: int
    dropped_a: int
    dropped_b: int
    diff: dict[str, float | None] = field(default_factory=dict)
    ci: dict[str, Interval | None] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"a": self.a, "b": self.b, "episodes": self.episodes, "dropped_a": self.dropped_a,
                               "dropped_b": self.dropped_b}
        for m in INTERVAL_METRICS:
            ci = self.ci.get(m)
            out[m] = self.diff.get(m)
            out[f"{m}_ci"] = list(ci) if ci else None
        return out


def _identity(e: dict) -> tuple:
    return e.get("scene_id"), e.get("instruction")


def paired_comparison(a: str, a_episodes: Sequence[dict], b: str, b_episodes: Sequence[dict],
                      boot: Bootstrap) -> PairedComparison:
    """Pair two runs' per-episode metrics (dicts with ``episode_id``, ``scene_id``, ``instruction``
    and the metric keys) by episode id, in A's order."""
    by_b = {str(e["episode_id"]): e for e in b_episodes}
    pairs = [(e, by_b[str(e["episode_id"])]) for e in a_episodes if str(e["episode_id"]) in by_b]
    if not pairs:
        raise DataError(f"{a} and {b} share no episode id: there is nothing to pair", where=f"{a}, {b}",
                        fix="pair runs of the same benchmark split (their episodes.jsonl hold the same ids)")
    differ = [str(x["episode_id"]) for x, y in pairs if _identity(x) != _identity(y)]
    if differ:
        shown = ", ".join(differ[:5]) + (" …" if len(differ) > 5 else "")
        raise DataError(f"{len(differ)} shared episode id(s) name different episodes in the two runs "
                        f"(scene or instruction differ): {shown}", where=f"{a}, {b}",
                        fix="pair runs of the same benchmark and split")
    res = PairedComparison(a, b, len(pairs), len(a_episodes) - len(pairs), len(by_b) - len(pairs))
    for m in INTERVAL_METRICS:
        key = EPISODE_KEYS[m]
        d = [100.0 * (float(x[key]) - float(y[key])) for x, y in pairs
             if x.get(key) is not None and y.get(key) is not None]
        res.diff[m] = float(np.mean(d)) if d else None
        res.ci[m] = boot.interval(d)
    return res

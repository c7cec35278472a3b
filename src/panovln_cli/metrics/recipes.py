"""How good a *recipe* is, not one run of it: several runs (seeds) of one recipe on the same episodes.

One training run is one draw of its recipe: on our synthetic benchmark two initialisations of the
same recipe differ by ~15 val_dev SR points, as much as any lever. ``panovln metrics --seeds
NAME=RUN,RUN… …`` therefore reports, per recipe, the mean over its runs and an interval that holds
both sources of chance, and compares recipes with that interval:

* :func:`recipe_summary` — the mean of each metric over the recipe's runs and shared episodes, each
  run's own mean, the runs' sample standard deviation (ddof 1; ``None`` for one run), and a two-way
  percentile bootstrap: every resample draws the runs with replacement (k of k) *and* the episodes
  with replacement (n of n, the same episodes for every run, since the runs saw the same episodes),
  and takes the mean over the drawn runs × drawn episodes.
* :func:`recipe_comparison` — recipe A minus recipe B on the episodes every run of both holds: each
  resample draws A's runs and B's runs independently and one set of episodes for both; with
  ``same_runs`` (an evaluation-time lever on the same trained checkpoints) the same run indices for both.
* :func:`cochran_q` — do a recipe's runs differ at all on these episodes? Cochran's Q test that every
  run has the same success probability (SR, OS: the 0/1 metrics), given each episode's difficulty.
  A large p says the run-to-run spread is what the episode × run chance of a split this size gives,
  so more episodes (not more seeds) would resolve the recipe; a small p says the seeds really differ.

The episode draws come from ``default_rng(seed)`` exactly as :func:`~.intervals.bootstrap_interval`
and :func:`~.intervals.paired_comparison` draw them, the run draws from a second generator, so a
recipe of one run has exactly the run's interval and one run against one run exactly ``--paired``'s
(for OS, SR and SPL, which every episode has; nDTW/SDTW leave out the episodes without references).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import DataError
from .intervals import _CHUNK, EPISODE_KEYS, INTERVAL_METRICS, Bootstrap, Interval

METHOD = ("two-way percentile bootstrap: runs (seeds) and episodes resampled with replacement, "
          "the episodes shared by the runs")

Run = tuple[str, Sequence[dict]]  # (run directory, its per-episode metrics)


def _parse_error(spec: str, why: str) -> DataError:
    return DataError(f"--seeds group {spec!r}: {why}", where="--seeds",
                     fix="give each recipe as NAME=RUN[,RUN…], e.g. baseline=runs/s42,runs/s43 lever=runs/l42")


def parse_group(spec: str) -> tuple[str, list[str]]:
    """``"NAME=RUN,RUN"`` → (NAME, [RUN, RUN]); a malformed group raises :class:`DataError`."""
    name, sep, runs = spec.partition("=")
    if not sep or not name.strip():
        raise _parse_error(spec, "no NAME= before the runs")
    paths = [p for p in runs.split(",") if p]
    if not paths:
        raise _parse_error(spec, "no run after the =")
    if len(set(paths)) < len(paths):
        raise _parse_error(spec, "a run is named twice (each run is one draw of the recipe)")
    return name.strip(), paths


def _matrix(runs: Sequence[Run], ids: Sequence[str], metric: str) -> np.ndarray:
    """Runs × episodes of ``metric`` ×100 (NaN where an episode lacks it, e.g. nDTW without references)."""
    key = EPISODE_KEYS[metric]
    out = np.full((len(runs), len(ids)), np.nan)
    for i, (_, episodes) in enumerate(runs):
        by_id = {str(e["episode_id"]): e for e in episodes}
        for j, eid in enumerate(ids):
            v = by_id[eid].get(key)
            if v is not None:
                out[i, j] = 100.0 * float(v)
    return out


def shared_episodes(runs: Sequence[Run]) -> list[str]:
    """The episode ids every run holds, in the first run's order; none shared raises :class:`DataError`."""
    common = set.intersection(*({str(e["episode_id"]) for e in eps} for _, eps in runs))
    ids = [str(e["episode_id"]) for e in runs[0][1] if str(e["episode_id"]) in common]
    if not ids:
        raise DataError("the runs share no episode id: a recipe's runs must be evaluated on the same episodes",
                        where=", ".join(r for r, _ in runs), fix="evaluate every run on the same benchmark split")
    return ids


def _run_draws(k: int, samples: int, seed: int, stream: int = 1) -> np.ndarray:
    """Run indices of every resample (k of k, with replacement), from their own generator ``[seed, stream]``."""
    return np.random.default_rng([seed, stream]).integers(0, k, size=(samples, k))


def _episode_draws(n: int, samples: int, seed: int):
    """The episode resamples in chunks: (start, indices of shape (rows, n)), the draws of :mod:`.intervals`."""
    rng = np.random.default_rng(seed)
    rows = max(1, _CHUNK // n)
    for start in range(0, samples, rows):
        yield start, rng.integers(0, n, size=(min(rows, samples - start), n))


def _means(x: np.ndarray, runs: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """Mean of ``x`` over each resample's drawn runs × drawn episodes (NaN cells left out)."""
    picked = x[runs[:, :, None], eps[:, None, :]]
    with warnings.catch_warnings():  # a resample of only undefined cells is NaN, left out by _quantiles
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(picked.reshape(len(picked), -1), axis=1)


def _quantiles(stats: np.ndarray, level: float) -> Interval | None:
    stats = stats[np.isfinite(stats)]
    if stats.size == 0:
        return None
    lo, hi = np.quantile(stats, [(1 - level) / 2, 1 - (1 - level) / 2])
    return float(lo), float(hi)


@dataclass
class RecipeSummary:
    name: str
    runs: list[str]
    episodes: int
    dropped: int  # episodes held by some runs only, left out
    mean: dict[str, float | None] = field(default_factory=dict)
    per_run: dict[str, list[float | None]] = field(default_factory=dict)
    sd: dict[str, float | None] = field(default_factory=dict)
    ci: dict[str, Interval | None] = field(default_factory=dict)
    differ_p: dict[str, float | None] = field(default_factory=dict)  # Cochran's Q p (BINARY metrics, ≥ 2 runs)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"recipe": self.name, "runs": self.runs, "episodes": self.episodes,
                               "dropped": self.dropped}
        for m in INTERVAL_METRICS:
            ci = self.ci.get(m)
            out[m] = self.mean.get(m)
            out[f"{m}_ci"] = list(ci) if ci else None
            out[f"{m}_per_run"] = self.per_run.get(m)
            out[f"{m}_sd"] = self.sd.get(m)
            if m in BINARY:
                out[f"{m}_differ_p"] = self.differ_p.get(m)
        return out


def _finite(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


BINARY = ("OS", "SR")  # the 0/1 per-episode metrics Cochran's Q applies to


def cochran_q(x: np.ndarray) -> tuple[float, int, float]:
    """Cochran's Q test on a runs × episodes 0/1 matrix: (Q, degrees of freedom k − 1, p).

    Q = (k − 1) (k Σ_runs C² − N²) / (k N − Σ_episodes R²) with C the runs' success counts, R the
    episodes' and N the total; under "every run has the same success probability" Q is χ² with k − 1
    degrees of freedom. Episodes every run solves or every run fails carry no information (they add
    k to N and k² to Σ R², nothing to Q); when no episode splits the runs, Q = 0 and p = 1. With two
    runs Q is McNemar's statistic without continuity correction."""
    from scipy.stats import chi2

    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[0] < 2 or not np.isin(x, (0.0, 1.0)).all():
        raise ValueError("cochran_q needs a runs × episodes matrix of 0/1 values with at least 2 runs")
    k = x.shape[0]
    c, r, n = x.sum(axis=1), x.sum(axis=0), x.sum()
    den = k * n - (r ** 2).sum()
    if den == 0:
        return 0.0, k - 1, 1.0
    q = float((k - 1) * (k * (c ** 2).sum() - n ** 2) / den)
    return q, k - 1, float(chi2.sf(q, k - 1))


def recipe_summary(name: str, runs: Sequence[Run], boot: Bootstrap) -> RecipeSummary:
    """The recipe's mean, per-run means, run spread and two-way interval (module docstring)."""
    ids = shared_episodes(runs)
    total = len(set().union(*({str(e["episode_id"]) for e in eps} for _, eps in runs)))
    res = RecipeSummary(name, [r for r, _ in runs], len(ids), total - len(ids))
    draws = _run_draws(len(runs), boot.samples, boot.seed)
    for m in INTERVAL_METRICS:
        x = _matrix(runs, ids, m)
        with np.errstate(invalid="ignore"):
            per_run = np.nanmean(x, axis=1) if x.size else np.array([])
        res.per_run[m] = [_finite(v) for v in per_run]
        res.mean[m] = _finite(np.nanmean(x)) if np.isfinite(x).any() else None
        fin = per_run[np.isfinite(per_run)]
        res.sd[m] = float(np.std(fin, ddof=1)) if fin.size > 1 else None
        stats = np.empty(boot.samples)
        for start, eps in _episode_draws(len(ids), boot.samples, boot.seed):
            stats[start:start + len(eps)] = _means(x, draws[start:start + len(eps)], eps)
        res.ci[m] = _quantiles(stats, boot.level) if res.mean[m] is not None else None
        if m in BINARY:
            res.differ_p[m] = cochran_q(x / 100.0)[2] if len(runs) > 1 and np.isfinite(x).all() else None
    return res


@dataclass
class RecipeComparison:
    a: str
    b: str
    runs_a: int
    runs_b: int
    episodes: int
    same_runs: bool = False  # runs drawn jointly (the k-th runs of A and B share a training run)
    diff: dict[str, float | None] = field(default_factory=dict)
    ci: dict[str, Interval | None] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"a": self.a, "b": self.b, "runs_a": self.runs_a, "runs_b": self.runs_b,
                               "episodes": self.episodes, "same_runs": self.same_runs}
        for m in INTERVAL_METRICS:
            ci = self.ci.get(m)
            out[m] = self.diff.get(m)
            out[f"{m}_ci"] = list(ci) if ci else None
        return out


def recipe_comparison(a: str, a_runs: Sequence[Run], b: str, b_runs: Sequence[Run],
                      boot: Bootstrap, *, same_runs: bool = False) -> RecipeComparison:
    """Recipe A minus recipe B on the episodes all their runs hold (module docstring).

    ``same_runs``: A's k-th run and B's k-th run come from one training run (an evaluation-time lever,
    e.g. a stop verifier, on the same checkpoints), so each resample draws the same run indices for
    both — the paired bootstrap over runs as well as episodes."""
    ids = shared_episodes([*a_runs, *b_runs])
    if same_runs and len(a_runs) != len(b_runs):
        raise DataError(f"--same-runs pairs the k-th run of {a} with the k-th run of {b}, but they have "
                        f"{len(a_runs)} and {len(b_runs)} runs", where="--seeds",
                        fix="give both recipes the same training runs in the same order, or drop --same-runs")
    res = RecipeComparison(a, b, len(a_runs), len(b_runs), len(ids), same_runs=same_runs)
    da = _run_draws(len(a_runs), boot.samples, boot.seed)
    db = da if same_runs else _run_draws(len(b_runs), boot.samples, boot.seed, stream=2)
    for m in INTERVAL_METRICS:
        xa, xb = _matrix(a_runs, ids, m), _matrix(b_runs, ids, m)
        both = np.isfinite(xa).any(axis=0) & np.isfinite(xb).any(axis=0)  # episodes with the value on both sides
        if not both.any():
            res.diff[m], res.ci[m] = None, None
            continue
        res.diff[m] = float(np.nanmean(xa[:, both]) - np.nanmean(xb[:, both]))
        xa, xb = np.where(both, xa, np.nan), np.where(both, xb, np.nan)
        stats = np.empty(boot.samples)
        for start, eps in _episode_draws(len(ids), boot.samples, boot.seed):
            sl = slice(start, start + len(eps))
            stats[sl] = _means(xa, da[sl], eps) - _means(xb, db[sl], eps)
        res.ci[m] = _quantiles(stats, boot.level)
    return res


SHOWN = ("SR", "SPL", "OS")  # md/latex columns; csv and json hold every metric of INTERVAL_METRICS


def _cell(v: float | None, ci: Interval | None, *, signed: bool = False) -> str:
    if v is None:
        return "–"
    head = f"{v + 0.0:+.1f}" if signed else f"{v:.1f}"
    return head if ci is None else f"{head} [{ci[0] + 0.0:.1f}, {ci[1] + 0.0:.1f}]"


def _per_run(vals: list[float | None]) -> str:
    return " / ".join("–" if v is None else f"{v:.1f}" for v in vals)


def recipe_grids(summaries: Sequence[RecipeSummary], pairs: Sequence[RecipeComparison], *, text: bool):
    """(title, Grid) of the recipe block and, with pairs, the recipe-difference block."""
    from .tables import Grid

    ms = SHOWN if text else INTERVAL_METRICS
    if text:
        cols = (["runs", "episodes"] + [c for m in ms for c in (f"{m} [95% CI]", f"{m} per run", f"{m} run SD")]
                + ["SR runs differ p"])
        rows = [[s.name, len(s.runs), s.episodes]
                + [c for m in ms for c in (_cell(s.mean[m], s.ci[m]), _per_run(s.per_run[m]),
                                           "–" if s.sd[m] is None else f"{s.sd[m]:.1f}")]
                + ["–" if s.differ_p.get("SR") is None else f"{s.differ_p['SR']:.3f}"] for s in summaries]
    else:
        cols = (["runs", "episodes"] + [c for m in ms for c in (m, f"{m}_lo", f"{m}_hi", f"{m}_sd", f"{m}_per_run")]
                + [f"{m}_differ_p" for m in BINARY])
        rows = [[s.name, len(s.runs), s.episodes]
                + [c for m in ms for c in (s.mean[m], *(s.ci[m] or (None, None)), s.sd[m],
                                           ";".join("" if v is None else f"{v:.6g}" for v in s.per_run[m]))]
                + [s.differ_p.get(m) for m in BINARY] for s in summaries]
    out = [("Recipes: mean over their runs (seeds) and shared episodes [95% CI, runs and episodes resampled]; "
            "runs differ p: Cochran's Q test that the runs have one success rate",
            Grid(cols, rows, None, "recipe"))]
    if pairs:
        if text:
            pcols = ["runs A", "runs B", "episodes"] + [f"Δ {m} [95% CI]" for m in ms]
            prows = [[f"{p.a} − {p.b}" + (" (same runs)" if p.same_runs else ""), p.runs_a, p.runs_b, p.episodes]
                     + [_cell(p.diff[m], p.ci[m], signed=True) for m in ms] for p in pairs]
        else:
            pcols = ["B", "runs_a", "runs_b", "episodes"] + [c for m in ms for c in (m, f"{m}_lo", f"{m}_hi")]
            prows = [[p.a, p.b, p.runs_a, p.runs_b, p.episodes]
                     + [c for m in ms for c in (p.diff[m], *(p.ci[m] or (None, None)))] for p in pairs]
        out.append(("Recipe differences A − B [95% CI: each recipe's runs resampled, the shared episodes jointly]",
                    Grid(pcols, prows, None, "A − B" if text else "A")))
    return out


def render_recipes(summaries: Sequence[RecipeSummary], pairs: Sequence[RecipeComparison], boot: Bootstrap,
                   fmt_name: str) -> str:
    """md, csv, latex or json text of the recipe summaries and their differences."""
    if fmt_name == "json":
        from ..fileio import dumps

        obj: dict[str, Any] = {"recipes": [s.to_json() for s in summaries],
                               "bootstrap": {**boot.to_json(), "method": METHOD}}
        if pairs:
            obj["recipe_paired"] = [p.to_json() for p in pairs]
        return dumps(obj, indent=2) + "\n"
    from .tables import latex_escape, render_csv, render_latex_raw, render_md_raw

    parts = []
    for title, grid in recipe_grids(summaries, pairs, text=fmt_name != "csv"):
        if fmt_name == "csv":
            parts.append(render_csv(grid))
        elif fmt_name == "latex":
            parts.append(f"% {latex_escape(title)}\n" + render_latex_raw(grid))
        else:
            parts.append(f"**{title}** ({boot.samples} resamples, seed {boot.seed})\n\n" + render_md_raw(grid))
    return "\n".join(parts)

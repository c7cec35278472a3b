"""The paper's plots from our own run directories; each writes ``NAME.png`` and ``NAME.csv``.

* ``uncertainty`` (eval RUNs): mean action uncertainty ``u_{t,i}`` (Eq. 2) per sequence position
  i = 1..H over all policy calls (``plans[].uncertainty`` of ``episodes.jsonl``), with the
  interquartile range shaded; CSV also has std and median.
* ``horizon`` (eval RUNs): a metric (SR by default) from ``summary.json`` against the prediction
  horizon ``policy.horizon`` of ``config.resolved.yaml``, one line per ``policy.observation``
  (ERP / perspective); runs with the same (observation, horizon) are averaged.
* ``data-scale`` (eval RUNs): the metric against the training-set size in episodes, one line per
  data source. Source: ``replay.data_source`` of the eval run's config if set, else the
  ``train.data`` entries of the checkpoint's training run (``config.resolved.yaml`` in
  ``policy.checkpoint`` or its parent) with their ``@N`` suffixes removed, joined by "+", else the
  eval run's own ``train.data``. Size: ``replay.train_size`` if set, else ΣN of the training run's
  ``train.data`` entries ``SOURCE@N`` (training's matched-count subsets), else ``train_episodes``
  in its ``summary.json``/``meta.json``, else ΣN of the eval run's own ``train.data``; a run
  without a size is an error naming the fix.
* ``turns`` (build-data ``stats.json`` files or their folders): the reference-path turn-angle
  distribution in 15° categories over turns ≥ 30° (see :mod:`turn_angles`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataError
from ..rundir import RunDir
from . import style

PLOTS = ("uncertainty", "horizon", "data-scale", "turns")
OBS_COLORS = {"erp": style.ERP_COLOR, "perspective": style.PERSPECTIVE_COLOR}
OBS_LABELS = {"erp": "ERP (panorama)", "perspective": "Perspective (90°)"}


def run_label(run: RunDir) -> str:
    return run.path.name or str(run.path)


def _metric(run: RunDir, metric: str) -> float:
    s = run.summary()
    if metric not in s:
        raise DataError(
            f"summary.json has no '{metric}'",
            where=str(run.path / "summary.json"),
            fix=f"choose --metric from: {', '.join(k for k in s if isinstance(s[k], (int, float)))}",
        )
    v = s[metric]
    if v is None or not isinstance(v, (int, float)):
        raise DataError(
            f"summary.json '{metric}' is not a number ({v!r})", where=str(run.path / "summary.json")
        )
    return float(v)


# ---------------------------------------------------------------- uncertainty vs position
def uncertainty_stats(run: RunDir) -> dict[str, np.ndarray]:
    rows: list[list[float]] = []
    for rec in run.iter_raw():
        for p in rec.get("plans") or []:
            u = p.get("uncertainty")
            if u:
                rows.append([float(x) for x in u])
    if not rows:
        raise DataError(
            "no policy call with 'uncertainty' in this run",
            where=str(run.episodes_path),
            fix="evaluate a policy that reports its action distribution (e.g. panovln)",
        )
    H = max(len(r) for r in rows)
    M = np.full((len(rows), H), np.nan)
    for i, r in enumerate(rows):
        M[i, : len(r)] = r
    with np.errstate(all="ignore"):
        return {
            "position": np.arange(1, H + 1),
            "mean": np.nanmean(M, 0),
            "std": np.nanstd(M, 0),
            "p25": np.nanpercentile(M, 25, 0),
            "median": np.nanpercentile(M, 50, 0),
            "p75": np.nanpercentile(M, 75, 0),
            "n": np.sum(np.isfinite(M), 0),
        }


def plot_uncertainty(runs: Sequence[RunDir], out: Path, *, dpi: int = 120, **_: Any) -> dict:
    fig = style.new_figure(6.0, 4.0, dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    rows = []
    for j, run in enumerate(runs):
        st = uncertainty_stats(run)
        c = style.SERIES_COLORS[j % len(style.SERIES_COLORS)]
        ax.fill_between(st["position"], st["p25"], st["p75"], color=c, alpha=0.18, linewidth=0)
        ax.plot(st["position"], st["mean"], "-o", color=c, ms=3.5, lw=2, label=f"{run_label(run)} (mean)")
        for i in range(len(st["position"])):
            rows.append(
                [
                    run_label(run),
                    int(st["position"][i]),
                    float(st["mean"][i]),
                    float(st["std"][i]),
                    float(st["p25"][i]),
                    float(st["median"][i]),
                    float(st["p75"][i]),
                    int(st["n"][i]),
                ]
            )
    ax.set_xlabel("sequence position i")
    ax.set_ylabel("action uncertainty  u = −log q(â)")
    ax.set_title("Action uncertainty per sequence position (band: 25–75 %)", fontsize=style.FONT_SIZE)
    ax.set_xlim(0.5, max(r[1] for r in rows) + 0.5)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    png = style.save_figure(fig, out / "uncertainty.png")
    csv = style.write_csv(
        out / "uncertainty.csv", ["run", "position", "mean", "std", "p25", "median", "p75", "n"], rows
    )
    return {"png": png, "csv": csv, "rows": rows}


# ---------------------------------------------------------------- SR vs horizon
def plot_horizon(runs: Sequence[RunDir], out: Path, *, metric: str = "SR", dpi: int = 120, **_: Any) -> dict:
    rows = []
    for run in runs:
        h = run.cfg_value("policy.horizon")
        obs = run.cfg_value("policy.observation", "erp")
        if h is None:
            raise DataError(
                "config.resolved.yaml has no policy.horizon",
                where=str(run.path / "config.resolved.yaml"),
                fix="pass eval run directories written by 'panovln eval'",
            )
        rows.append([run_label(run), str(obs), int(h), _metric(run, metric)])
    fig = style.new_figure(6.0, 4.0, dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    series = sorted({r[1] for r in rows}, key=lambda o: (o != "erp", o))
    for j, obs in enumerate(series):
        hs = sorted({r[2] for r in rows if r[1] == obs})
        ys = [float(np.mean([r[3] for r in rows if r[1] == obs and r[2] == h])) for h in hs]
        c = OBS_COLORS.get(obs, style.SERIES_COLORS[j % len(style.SERIES_COLORS)])
        ax.plot(hs, ys, "-o", color=c, lw=2, ms=6, label=OBS_LABELS.get(obs, obs))
        for h, y in zip(hs, ys):
            ax.annotate(
                f"{y:.1f}",
                (h, y),
                textcoords="offset points",
                xytext=(0, 7),
                ha="center",
                fontsize=8,
                color=c,
            )
    ax.set_xticks(sorted({r[2] for r in rows}))
    ax.set_xlabel("prediction horizon H (actions)")
    ax.set_ylabel(f"{metric} (%)")
    ax.set_title(f"{metric} vs prediction horizon", fontsize=style.FONT_SIZE)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.margins(y=0.15)
    fig.tight_layout()
    png = style.save_figure(fig, out / "horizon.png")
    csv = style.write_csv(out / "horizon.csv", ["run", "observation", "horizon", metric], rows)
    return {"png": png, "csv": csv, "rows": rows}


# ---------------------------------------------------------------- SR vs training-set size
def _training_run_dirs(run: RunDir) -> list[Path]:
    ck = run.cfg_value("policy.checkpoint")
    if not ck:
        return []
    p = Path(str(ck))
    if not p.is_absolute() and not p.exists():
        p = run.path / p
    cands = [p, p.parent] if p.is_dir() else [p.parent]
    return [c for c in cands if (c / "config.resolved.yaml").is_file()]


def _parse_train_data(data: Any) -> tuple[str | None, int | None]:
    """``train.data`` -> (sources without their ``@N`` joined by "+", ΣN if every entry has ``@N``)."""
    from ..training.samples import split_source_limit

    if not data:
        return None, None
    parts = [split_source_limit(str(s)) for s in data]
    sizes = [n for _, n in parts]
    return "+".join(src for src, _ in parts), (sum(sizes) if all(n is not None for n in sizes) else None)


def data_source_and_size(run: RunDir) -> tuple[str, int]:
    """(source, size in episodes) for the data-scale plot; see the module docstring for the order."""
    import yaml

    from ..fileio import read_json

    source = run.cfg_value("replay.data_source")
    size = run.cfg_value("replay.train_size")
    for tdir in _training_run_dirs(run):
        tcfg = yaml.safe_load((tdir / "config.resolved.yaml").read_text()) or {}
        t_src, t_n = _parse_train_data((tcfg.get("train") or {}).get("data"))
        source = source if source is not None else t_src
        size = size if size is not None else t_n
        for name, key in (("summary.json", "train_episodes"), ("meta.json", "train_episodes"),
                          ("samples.json", "episodes")):  # samples.json: what panovln train writes
            f = tdir / name
            if size is None and f.is_file():
                d = read_json(f)
                if isinstance(d, dict) and isinstance(d.get(key), (int, float)):
                    size = int(d[key])
    own_src, own_n = _parse_train_data(run.cfg_value("train.data"))
    source = source if source is not None else (own_src or "unknown")
    size = size if size is not None else own_n
    if size is None:
        raise DataError(
            "cannot tell the training-set size of this run",
            where=str(run.path / "config.resolved.yaml"),
            fix="train with train.data entries 'SOURCE@N' and keep the checkpoint in its training run "
            "directory, or evaluate with --set replay.train_size=N (and --set replay.data_source=NAME)",
        )
    return str(source), int(size)


def plot_data_scale(
    runs: Sequence[RunDir], out: Path, *, metric: str = "SR", dpi: int = 120, **_: Any
) -> dict:
    rows = []
    for run in runs:
        src, size = data_source_and_size(run)
        rows.append([run_label(run), src, size, _metric(run, metric)])
    fig = style.new_figure(6.4, 4.0, dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    sources = sorted({r[1] for r in rows})
    for j, src in enumerate(sources):
        xs = sorted({r[2] for r in rows if r[1] == src})
        ys = [float(np.mean([r[3] for r in rows if r[1] == src and r[2] == x])) for x in xs]
        ax.plot(xs, ys, "-o", color=style.SERIES_COLORS[j % len(style.SERIES_COLORS)], lw=2, ms=6, label=src)
    sizes = [r[2] for r in rows if r[2] > 0]
    if sizes and max(sizes) / max(min(sizes), 1) >= 8:
        ax.set_xscale("log")
    ax.set_xlabel("training-set size (episodes)")
    ax.set_ylabel(f"{metric} (%)")
    ax.set_title(f"{metric} vs training-set size per data source", fontsize=style.FONT_SIZE)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, title="data source", title_fontsize=8)
    ax.margins(y=0.15)
    fig.tight_layout()
    png = style.save_figure(fig, out / "data-scale.png")
    csv = style.write_csv(out / "data-scale.csv", ["run", "source", "train_size", metric], rows)
    return {"png": png, "csv": csv, "rows": rows}


# ---------------------------------------------------------------- dispatcher
def make_plot(
    name: str,
    inputs: Sequence[str | Path],
    out: str | Path,
    *,
    metric: str = "SR",
    dpi: int = 120,
    bin_deg: float | None = None,
    min_deg: float | None = None,
) -> dict:
    """Write ``out/NAME.png`` + ``out/NAME.csv``; ``inputs`` are run dirs (stats files for ``turns``)."""
    if name not in PLOTS:
        raise DataError(f"unknown plot '{name}'", where="--plot", fix=f"choose one of: {', '.join(PLOTS)}")
    if not inputs:
        raise DataError(
            f"the '{name}' plot needs at least one input",
            where="--plot",
            fix="pass eval run directories (build-data stats.json files for 'turns')",
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if name == "turns":
        from .turn_angles import plot_turns

        kw = {k: v for k, v in (("bin_deg", bin_deg), ("min_deg", min_deg)) if v is not None}
        return plot_turns(inputs, out, dpi=dpi, **kw)
    fn: Callable[..., dict] = {
        "uncertainty": plot_uncertainty,
        "horizon": plot_horizon,
        "data-scale": plot_data_scale,
    }[name]
    runs = [RunDir(p, require_episodes=(name == "uncertainty")) for p in inputs]
    return fn(runs, out, metric=metric, dpi=dpi)

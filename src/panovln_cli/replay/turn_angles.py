"""Reference-path turn-angle distribution (Appendix "Reference-path turns"): 15° categories,
normalised over the turns of at least 30°, with the share of the 45°–180° categories.

Inputs, each one source (label = the file's ``name``/``source`` field, else its folder / file name):

* a build-data ``stats.json`` (or a folder holding one) with either
  ``"turn_angles_deg": [float, ...]`` — one value per reference-path vertex, the absolute change
  of walking direction in the horizontal plane in degrees (0–180; the sign is ignored) — at the
  top level or under ``"turns"`` (build-data's report: ``turns.turn_angles_deg``), or a histogram
  ``"turn_angle_histogram": {"bin_edges_deg": [e0, e1, ...], "counts": [n0, ...]}`` (or
  ``turns.bins_deg`` + ``turns.counts``) whose bins each fall inside one 15° category;
* a VLN-CE episode file (``{split}.json[.gz]`` with ``"episodes"``): turns are computed from each
  episode's ``reference_path`` with :func:`path_turn_angles`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..config.sections.replay import TURN_BIN_DEG, TURN_MIN_DEG, TURN_WIDE_DEG
from ..errors import DataError
from ..fileio import read_json
from . import style


def path_turn_angles(points: Any) -> np.ndarray:
    """Absolute direction changes (degrees) along a path in the X–Z plane — build-data's definition
    (``routes.branching.turn_angles_deg``: segments shorter than 0.5 m merged), so episode files and
    ``stats.json`` agree."""
    from ..routes.branching import turn_angles_deg

    pts = [np.asarray(p, dtype=np.float64) for p in np.asarray(points, dtype=np.float64).reshape(-1, 3)]
    return np.asarray(turn_angles_deg(pts), dtype=np.float64)


def category_edges(bin_deg: float = TURN_BIN_DEG, min_deg: float = TURN_MIN_DEG) -> np.ndarray:
    n = int(round((180.0 - min_deg) / bin_deg))
    if n < 1 or not math.isclose(min_deg + n * bin_deg, 180.0, abs_tol=1e-6):
        raise DataError(
            f"turn categories of {bin_deg:g}° from {min_deg:g}° do not end at 180°",
            where="replay.turn_bin_deg / replay.turn_min_deg",
            fix="use e.g. 15° bins from 30°",
        )
    return min_deg + bin_deg * np.arange(n + 1)


def bin_angles(angles: Sequence[float], edges: np.ndarray) -> np.ndarray:
    """Counts per category; the last category includes 180°; angles below the first edge are dropped."""
    a = np.abs(np.asarray(angles, dtype=np.float64))
    a = a[np.isfinite(a) & (a >= edges[0] - 1e-9) & (a <= 180.0 + 1e-9)]
    idx = np.clip(np.searchsorted(edges, a, side="right") - 1, 0, len(edges) - 2)
    return np.bincount(idx, minlength=len(edges) - 1).astype(np.int64)


def _rebin(hist: dict, edges: np.ndarray, where: str) -> np.ndarray:
    try:
        e = np.asarray(hist["bin_edges_deg"], dtype=np.float64)
        c = np.asarray(hist["counts"], dtype=np.float64)
    except (KeyError, TypeError, ValueError) as exc:
        raise DataError("turn_angle_histogram needs 'bin_edges_deg' and 'counts'", where=where) from exc
    if len(e) != len(c) + 1:
        raise DataError("turn_angle_histogram: len(bin_edges_deg) must be len(counts) + 1", where=where)
    out = np.zeros(len(edges) - 1)
    for lo, hi, n in zip(e[:-1], e[1:], c):
        if hi <= edges[0] + 1e-9:
            continue
        k = int(np.searchsorted(edges, lo + 1e-9, side="right") - 1)
        if lo < edges[0] - 1e-9 or k >= len(out) or hi > edges[k + 1] + 1e-9:
            raise DataError(
                f"histogram bin [{lo:g}, {hi:g})° straddles a {edges[1] - edges[0]:g}° category",
                where=where,
                fix="write 'turn_angles_deg' (raw angles) or bins aligned to the categories",
            )
        out[k] += n
    return out


def load_source(path: str | Path, edges: np.ndarray) -> tuple[str, np.ndarray]:
    """(label, counts per category) of one input (stats.json / folder / VLN-CE episode file)."""
    p = Path(path)
    if p.is_dir():
        p = p / "stats.json"
    if not p.is_file():
        raise DataError(
            f"turn statistics not found: {p}",
            where=str(path),
            fix="pass a build-data stats.json (or its folder) or a VLN-CE {split}.json.gz",
        )
    d = read_json(p)
    label = p.parent.name if p.name == "stats.json" else p.name.split(".")[0]
    if isinstance(d, dict):
        label = str(d.get("name") or d.get("source") or label)
        nested = d.get("turns") if isinstance(d.get("turns"), dict) else {}
        for raw in (d.get("turn_angles_deg"), nested.get("turn_angles_deg")):
            if raw is not None:
                return label, bin_angles(raw, edges)
        if "turn_angle_histogram" in d:
            return label, _rebin(d["turn_angle_histogram"], edges, str(p))
        if "bins_deg" in nested and "counts" in nested:
            return label, _rebin(
                {"bin_edges_deg": nested["bins_deg"], "counts": nested["counts"]}, edges, str(p)
            )
        if "episodes" in d:
            angles = [
                path_turn_angles(ep["reference_path"]) for ep in d["episodes"] if ep.get("reference_path")
            ]
            return label, bin_angles(np.concatenate(angles) if angles else [], edges)
    raise DataError(
        "no turn angles in this file",
        where=str(p),
        fix="stats.json needs 'turn_angles_deg' (list of degrees) or 'turn_angle_histogram'",
    )


def plot_turns(
    inputs: Sequence[str | Path],
    out: Path,
    *,
    bin_deg: float = TURN_BIN_DEG,
    min_deg: float = TURN_MIN_DEG,
    dpi: int = 120,
) -> dict:
    edges = category_edges(bin_deg, min_deg)
    sources = [load_source(p, edges) for p in inputs]
    total = float(sum(c.sum() for _, c in sources))
    if total <= 0:
        raise DataError(f"no turns of at least {min_deg:g}° in the inputs", where=", ".join(map(str, inputs)))
    pooled = sum(c for _, c in sources)
    wide = float(pooled[edges[:-1] >= TURN_WIDE_DEG - 1e-9].sum()) / total * 100.0
    fig = style.new_figure(7.0, 4.0, dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(len(edges) - 1)
    bottom = np.zeros(len(x))
    for j, (label, c) in enumerate(sources):
        frac = 100.0 * c / total
        ax.bar(
            x,
            frac,
            0.8,
            bottom=bottom,
            color=style.SERIES_COLORS[j % len(style.SERIES_COLORS)],
            label=label if len(sources) > 1 else None,
            edgecolor="white",
            linewidth=0.5,
        )
        bottom += frac
    for xi, v in zip(x, bottom):
        ax.text(xi, v + 0.3, f"{v:.1f}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x)
    ax.set_xticklabels([f"{a:g}–{b:g}" for a, b in zip(edges[:-1], edges[1:])], rotation=35, fontsize=8)
    ax.set_xlabel("turn angle (°)")
    ax.set_ylabel(f"share of turns ≥ {min_deg:g}° (%)")
    ax.set_title(
        f"Reference-path turns: N = {int(total):,} turns ≥ {min_deg:g}°, "
        f"{TURN_WIDE_DEG:g}°–180°: {wide:.1f} %",
        fontsize=style.FONT_SIZE,
    )
    ax.grid(axis="y", alpha=0.3)
    ax.set_ylim(0, max(bottom) * 1.15 + 1)
    if len(sources) > 1:
        ax.legend(fontsize=8)
    fig.tight_layout()
    png = style.save_figure(fig, out / "turns.png")
    rows = []
    for i in range(len(x)):
        row: list[Any] = [float(edges[i]), float(edges[i + 1])]
        row += [int(c[i]) for _, c in sources]
        row += [int(pooled[i]), 100.0 * float(pooled[i]) / total]
        rows.append(row)
    header = ["lo_deg", "hi_deg", *[f"count_{label}" for label, _ in sources], "count", "percent"]
    csv = style.write_csv(out / "turns.csv", header, rows)
    return {"png": png, "csv": csv, "rows": rows, "total": int(total), "wide_percent": wide}

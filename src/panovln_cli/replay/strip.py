"""Panorama strips: the chosen observations with numbers matching the map's markers, the
instruction and the episode's metrics — alone (``strip.png``) or beside the map (``case.png``,
the paper's navigation-case layout).
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import style
from .topdown import draw_topdown

_METRIC_LABELS = (
    ("ne", "NE", "{:.2f} m"),
    ("success", "SR", "{:.0f}"),
    ("os", "OS", "{:.0f}"),
    ("spl", "SPL", "{:.2f}"),
    ("ndtw", "nDTW", "{:.2f}"),
    ("sdtw", "SDTW", "{:.2f}"),
    ("path_length", "PL", "{:.1f} m"),
    ("steps", "steps", "{:.0f}"),
    ("calls", "calls", "{:.0f}"),
)


def metrics_line(metrics: Mapping[str, Any]) -> str:
    parts = []
    for key, label, fmt in _METRIC_LABELS:
        if key in metrics and metrics[key] is not None:
            v = metrics[key]
            try:
                f = float(v)
                parts.append(f"{label} {'inf' if math.isinf(f) else fmt.format(f)}")
            except (TypeError, ValueError):
                parts.append(f"{label} {v}")
    return "   ".join(parts)


def _badge(ax: Any, num: int) -> None:
    ax.text(
        0.012,
        0.96,
        str(num),
        transform=ax.transAxes,
        ha="left",
        va="top",
        fontsize=10,
        fontweight="bold",
        color="black",
        bbox={"boxstyle": "circle,pad=0.25", "facecolor": "white", "edgecolor": "black", "linewidth": 1.2},
    )


def _draw_pano(ax: Any, img: np.ndarray, num: int, caption: str | None) -> None:
    ax.imshow(img, interpolation="bilinear")
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_linewidth(0.6)
    _badge(ax, num)
    if caption:
        ax.set_title(caption, fontsize=8, pad=2)


def _text_block(
    fig: Any, rect: Sequence[float], instruction: str, metrics: Mapping[str, Any], width_chars: int
) -> None:
    ax = fig.add_axes(rect)
    ax.axis("off")
    wrapped = textwrap.fill(instruction.strip() or "(no instruction)", width=width_chars)
    ax.text(
        0.0,
        1.0,
        "Instruction: " + wrapped if wrapped else "",
        ha="left",
        va="top",
        fontsize=9,
        wrap=False,
        transform=ax.transAxes,
    )
    ax.text(
        0.0,
        0.0,
        metrics_line(metrics),
        ha="left",
        va="bottom",
        fontsize=9,
        family="monospace",
        transform=ax.transAxes,
    )


def render_strip(
    path: Any,
    panoramas: Sequence[np.ndarray],
    numbers: Sequence[int],
    instruction: str,
    metrics: Mapping[str, Any],
    *,
    captions: Sequence[str] | None = None,
    title: str | None = None,
    dpi: int = 120,
    pano_width_in: float = 4.0,
) -> Any:
    """A row of panoramas (2:1) with numbered badges, then the instruction and the metrics."""
    n = max(1, len(panoramas))
    lines = max(1, len(textwrap.wrap(instruction, width=int(30 * n))))
    text_h = 0.35 + 0.17 * lines
    pano_h = pano_width_in / 2.0
    W = pano_width_in * n + 0.2 * (n + 1)
    H = pano_h + 0.45 + text_h + (0.3 if title else 0.0)
    fig = style.new_figure(W, H, dpi=dpi)
    top = 1.0 - (0.3 / H if title else 0.05 / H)
    for i, (img, num) in enumerate(zip(panoramas, numbers)):
        left = (0.2 + i * (pano_width_in + 0.2)) / W
        ax = fig.add_axes([left, top - (pano_h + 0.25) / H, pano_width_in / W, pano_h / H])
        _draw_pano(ax, img, num, captions[i] if captions else None)
    if title:
        fig.suptitle(title, fontsize=style.FONT_SIZE, y=1.0 - 0.05 / H, va="top")
    _text_block(fig, [0.2 / W, 0.1 / H, 1 - 0.4 / W, (text_h - 0.05) / H], instruction, metrics, int(30 * n))
    return style.save_figure(fig, path)


def render_case(
    path: Any,
    tdmap: Any,
    executed: np.ndarray,
    reference: np.ndarray,
    goal: Any,
    success_radius: float,
    markers: Sequence[tuple[int, np.ndarray]],
    panoramas: Sequence[np.ndarray],
    instruction: str,
    metrics: Mapping[str, Any],
    *,
    captions: Sequence[str] | None = None,
    title: str | None = None,
    dpi: int = 120,
) -> Any:
    """The navigation-case figure: map (left), the numbered panoramas in reading order in a
    2-column grid (right), the full instruction and the metrics underneath."""
    n = max(1, len(panoramas))
    ncol = 2 if n > 1 else 1
    nrow = math.ceil(n / ncol)
    pano_w = 3.6
    pano_h = pano_w / 2.0
    grid_h = nrow * (pano_h + 0.3)
    map_w = max(3.2, grid_h)
    lines = max(1, len(textwrap.wrap(instruction, width=int(13 * (map_w + ncol * pano_w)))))
    text_h = 0.4 + 0.17 * lines
    W = 0.3 + map_w + 0.3 + ncol * (pano_w + 0.15)
    H = 0.35 + max(grid_h, map_w * 0.9) + text_h + (0.3 if title else 0.0)
    fig = style.new_figure(W, H, dpi=dpi)
    top = 1.0 - (0.35 / H if title else 0.1 / H)
    body_h = max(grid_h, map_w * 0.9)
    ax_map = fig.add_axes([0.45 / W, top - body_h / H + 0.3 / H, (map_w - 0.3) / W, (body_h - 0.35) / H])
    draw_topdown(
        ax_map,
        tdmap,
        executed,
        reference,
        goal=goal,
        success_radius=success_radius,
        markers=markers,
        legend=True,
    )
    for i, img in enumerate(panoramas):
        r, c = divmod(i, ncol)
        left = (0.3 + map_w + 0.3 + c * (pano_w + 0.15)) / W
        bottom = top - ((r + 1) * (pano_h + 0.3) - 0.05) / H
        ax = fig.add_axes([left, bottom, pano_w / W, pano_h / H])
        _draw_pano(ax, img, markers[i][0] if i < len(markers) else i + 1, captions[i] if captions else None)
    if title:
        fig.suptitle(title, fontsize=style.FONT_SIZE, y=1.0 - 0.05 / H, va="top")
    _text_block(
        fig,
        [0.3 / W, 0.1 / H, 1 - 0.6 / W, (text_h - 0.05) / H],
        instruction,
        metrics,
        int(13 * (map_w + ncol * pano_w)),
    )
    out = style.save_figure(fig, path)
    return {"path": out, "to_px": lambda pts: style.data_to_image_px(fig, ax_map, np.asarray(pts)[:, [0, 2]])}

"""Top-down trajectory maps: walkable area, executed (blue) and reference (green) paths,
start, goal with its success circle, and numbered markers at chosen observations.

Two renderers share the same view: :func:`draw_topdown` (matplotlib axes, for PNG figures) and
:class:`MapRaster` (numpy/OpenCV, a cheap per-frame inset for videos). World (x, z) is drawn
with +X to the right and +Z downwards, i.e. the map's rows (``TopDownMap``: row grows with +Z).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config.sections.eval import SUCCESS_DISTANCE_M
from ..sim.base import TopDownMap
from . import style


@dataclass(frozen=True)
class View:
    """The world window shown: x in [x0, x1], z in [z0, z1] (metres)."""

    x0: float
    x1: float
    z0: float
    z1: float


def choose_view(
    tdmap: TopDownMap,
    paths: Sequence[np.ndarray],
    goal: np.ndarray | None,
    radius: float,
    margin_m: float = 1.0,
) -> View:
    """Bounding box of the paths (and the goal's circle) plus a margin, at least 4 m wide."""
    pts = [np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in paths if len(p)]
    pts = np.concatenate(pts) if pts else np.zeros((0, 3))
    xs, zs = list(pts[:, 0]), list(pts[:, 2])
    if goal is not None:
        xs += [goal[0] - radius, goal[0] + radius]
        zs += [goal[2] - radius, goal[2] + radius]
    if not xs:  # nothing to frame: the whole map
        rows, cols = tdmap.mask.shape
        ox, oz = tdmap.origin_xz
        return View(ox, ox + cols * tdmap.cell_m, oz, oz + rows * tdmap.cell_m)
    x0, x1 = min(xs) - margin_m, max(xs) + margin_m
    z0, z1 = min(zs) - margin_m, max(zs) + margin_m
    for lo, hi, axis in ((x0, x1, 0), (z0, z1, 1)):
        if hi - lo < 4.0:
            c = 0.5 * (lo + hi)
            if axis == 0:
                x0, x1 = c - 2.0, c + 2.0
            else:
                z0, z1 = c - 2.0, c + 2.0
    return View(x0, x1, z0, z1)


def mask_rgb(tdmap: TopDownMap) -> np.ndarray:
    img = np.empty(tdmap.mask.shape + (3,), dtype=np.uint8)
    img[:] = style.BLOCKED_RGB
    img[tdmap.mask.astype(bool)] = style.WALKABLE_RGB
    return img


def _xz(points: Any) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return p[:, [0, 2]]


def spread_markers(
    points: Sequence[np.ndarray], view: View, min_sep_frac: float = 0.045
) -> list[tuple[float, float]]:
    """(dx, dz) offsets that keep numbered markers apart: markers closer than ``min_sep_frac``
    of the view to an earlier one are placed around it on a circle of that radius."""
    sep = min_sep_frac * max(view.x1 - view.x0, view.z1 - view.z0)
    out: list[tuple[float, float]] = []
    for i, p in enumerate(points):
        crowd = [j for j in range(i) if math.hypot(points[j][0] - p[0], points[j][2] - p[2]) < sep]
        if not crowd:
            out.append((0.0, 0.0))
            continue
        k = len(crowd)
        ang = -math.pi / 2 + k * (2 * math.pi / 6)
        out.append((1.6 * sep * math.cos(ang), 1.6 * sep * math.sin(ang)))
    return out


def _draw_map(ax: Any, tdmap: TopDownMap) -> None:
    """The walkable mask in world metres (outside it reads as not walkable)."""
    rows, cols = tdmap.mask.shape
    ox, oz = tdmap.origin_xz
    ax.set_facecolor(style.mpl_rgb(style.BLOCKED_RGB))  # outside the map reads as not walkable
    ax.imshow(
        mask_rgb(tdmap),
        origin="upper",
        interpolation="nearest",
        extent=(ox, ox + cols * tdmap.cell_m, oz + rows * tdmap.cell_m, oz),
        zorder=0,
    )


def _draw_paths(ax: Any, executed: np.ndarray, reference: np.ndarray, goal: np.ndarray | None,
                success_radius: float) -> None:
    """Success circle, reference (green), executed path (blue) with its start, and the goal star."""
    from matplotlib.patches import Circle

    blue, green, red = (style.mpl_rgb(c) for c in (style.EXECUTED_RGB, style.REFERENCE_RGB, style.GOAL_RGB))
    if goal is not None:
        ax.add_patch(
            Circle(
                (goal[0], goal[2]),
                success_radius,
                fill=True,
                facecolor=(*red, 0.06),
                edgecolor=red,
                linestyle="--",
                linewidth=1.4,
                zorder=1,
            )
        )
    if len(reference):
        r = _xz(reference)
        ax.plot(
            r[:, 0], r[:, 1], color=green, linewidth=style.LINE_WIDTH + 1.2, solid_capstyle="round", zorder=2
        )
    if len(executed):
        e = _xz(executed)
        ax.plot(e[:, 0], e[:, 1], color=blue, linewidth=style.LINE_WIDTH, solid_capstyle="round", zorder=3)
        ax.plot(
            [e[0, 0]],
            [e[0, 1]],
            marker="o",
            markersize=9,
            color=style.mpl_rgb(style.START_RGB),
            markeredgecolor="white",
            zorder=5,
        )
    if goal is not None:
        ax.plot([goal[0]], [goal[2]], marker="*", markersize=16, color=red, markeredgecolor="white", zorder=5)


def _draw_markers(ax: Any, markers: Sequence[tuple[int, np.ndarray]], view: View) -> None:
    """Numbered markers; several on one spot fan out with a leader line."""
    for num, p, (ox_, oz_) in zip(
        [m[0] for m in markers], [m[1] for m in markers], spread_markers([m[1] for m in markers], view)
    ):
        if ox_ or oz_:  # several markers on one spot (the agent stood still): fan out, leader line
            ax.plot([p[0], p[0] + ox_], [p[2], p[2] + oz_], color="black", lw=0.8, zorder=6)
            p = (p[0] + ox_, 0.0, p[2] + oz_)
        ax.plot(
            [p[0]],
            [p[2]],
            marker="o",
            markersize=15,
            color="white",
            markeredgecolor="black",
            markeredgewidth=1.3,
            zorder=6,
        )
        ax.text(p[0], p[2], str(num), ha="center", va="center", fontsize=8, fontweight="bold", zorder=7)


def _draw_legend(ax: Any, success_radius: float) -> None:
    from matplotlib.lines import Line2D

    blue, green, red = (style.mpl_rgb(c) for c in (style.EXECUTED_RGB, style.REFERENCE_RGB, style.GOAL_RGB))
    handles = [
        Line2D([], [], color=blue, lw=style.LINE_WIDTH, label="executed"),
        Line2D([], [], color=green, lw=style.LINE_WIDTH, label="reference"),
        Line2D([], [], color=style.mpl_rgb(style.START_RGB), marker="o", lw=0, label="start"),
        Line2D([], [], color=red, marker="*", markersize=11, lw=0, label="goal"),
        Line2D([], [], color=red, ls="--", lw=1.4, label=f"{success_radius:g} m success"),
    ]
    ax.legend(handles=handles, loc="best", fontsize=7, framealpha=0.85)


def draw_topdown(
    ax: Any,
    tdmap: TopDownMap,
    executed: np.ndarray,
    reference: np.ndarray,
    *,
    goal: np.ndarray | None = None,
    success_radius: float = SUCCESS_DISTANCE_M,
    markers: Sequence[tuple[int, np.ndarray]] = (),
    view: View | None = None,
    legend: bool = True,
    title: str | None = None,
) -> View:
    """Draw the map on matplotlib axes in world metres; returns the view used."""
    executed = np.asarray(executed, dtype=np.float64).reshape(-1, 3)
    reference = np.asarray(reference, dtype=np.float64).reshape(-1, 3)
    if view is None:
        view = choose_view(tdmap, [executed, reference], goal, success_radius)
    _draw_map(ax, tdmap)
    _draw_paths(ax, executed, reference, goal, success_radius)
    _draw_markers(ax, markers, view)
    ax.set_xlim(view.x0, view.x1)
    ax.set_ylim(view.z1, view.z0)  # +Z downwards, like the map's rows
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.tick_params(labelsize=8)
    if title:
        ax.set_title(title, fontsize=style.FONT_SIZE)
    if legend:
        _draw_legend(ax, success_radius)
    return view


def render_topdown(
    path: Any,
    tdmap: TopDownMap,
    executed: np.ndarray,
    reference: np.ndarray,
    *,
    goal: np.ndarray | None = None,
    success_radius: float = SUCCESS_DISTANCE_M,
    markers: Sequence[tuple[int, np.ndarray]] = (),
    title: str | None = None,
    dpi: int = 120,
    size_in: float = 5.0,
) -> dict:
    """Write the top-down PNG; returns ``{"path", "view", "to_px"}`` (``to_px``: world -> PNG pixels)."""
    view = choose_view(tdmap, [executed, reference], goal, success_radius)
    aspect = (view.z1 - view.z0) / max(view.x1 - view.x0, 1e-6)
    fig = style.new_figure(size_in, max(2.5, min(10.0, size_in * aspect * 0.95 + 0.6)), dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    draw_topdown(
        ax,
        tdmap,
        executed,
        reference,
        goal=goal,
        success_radius=success_radius,
        markers=markers,
        view=view,
        title=title,
    )
    fig.tight_layout()
    out = style.save_figure(fig, path)

    def to_px(points: Any) -> np.ndarray:
        return style.data_to_image_px(fig, ax, _xz(points))

    return {"path": out, "view": view, "to_px": to_px}


class MapRaster:
    """A small RGB map (OpenCV drawing) for video insets: static layer once, agent per frame."""

    def __init__(
        self,
        tdmap: TopDownMap,
        executed: np.ndarray,
        reference: np.ndarray,
        *,
        goal: np.ndarray | None = None,
        success_radius: float = SUCCESS_DISTANCE_M,
        max_size: int = 240,
    ):
        import cv2

        self.executed = np.asarray(executed, dtype=np.float64).reshape(-1, 3)
        view = choose_view(tdmap, [self.executed, reference], goal, success_radius, margin_m=0.6)
        w_m, h_m = view.x1 - view.x0, view.z1 - view.z0
        self.scale = max_size / max(w_m, h_m)  # pixels per metre
        self.view = view
        self.size = (max(8, int(round(w_m * self.scale))), max(8, int(round(h_m * self.scale))))
        # sample the walkability mask at the inset's pixel centres
        cols = (view.x0 + (np.arange(self.size[0]) + 0.5) / self.scale - tdmap.origin_xz[0]) / tdmap.cell_m
        rows = (view.z0 + (np.arange(self.size[1]) + 0.5) / self.scale - tdmap.origin_xz[1]) / tdmap.cell_m
        ci, ri = np.floor(cols).astype(int), np.floor(rows).astype(int)
        H, W = tdmap.mask.shape
        inside = (ri[:, None] >= 0) & (ri[:, None] < H) & (ci[None, :] >= 0) & (ci[None, :] < W)
        walk = np.zeros((self.size[1], self.size[0]), dtype=bool)
        rr, cc = np.clip(ri, 0, H - 1), np.clip(ci, 0, W - 1)
        walk[inside] = tdmap.mask.astype(bool)[np.ix_(rr, cc)][inside]
        img = np.empty((self.size[1], self.size[0], 3), dtype=np.uint8)
        img[:] = style.BLOCKED_RGB
        img[walk] = style.WALKABLE_RGB
        self.line = max(2, int(round(self.scale * 0.08)))
        if goal is not None:
            g = self._px(np.asarray(goal)[None])[0]
            cv2.circle(img, tuple(g), int(round(success_radius * self.scale)), style.GOAL_RGB, 1, cv2.LINE_AA)
        if len(reference):
            cv2.polylines(img, [self._px(reference)], False, style.REFERENCE_RGB, self.line + 1, cv2.LINE_AA)
        if goal is not None:
            cv2.circle(img, tuple(g), self.line + 2, style.GOAL_RGB, -1, cv2.LINE_AA)
        self.static = img
        self.exec_px = self._px(self.executed)

    def _px(self, pts: Any) -> np.ndarray:
        p = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
        u = (p[:, 0] - self.view.x0) * self.scale
        v = (p[:, 2] - self.view.z0) * self.scale
        return np.stack([u, v], axis=1).round().astype(np.int32)

    def frame(self, index: int, heading: float | None = None) -> np.ndarray:
        """The inset with the executed path up to position ``index`` and the agent there."""
        import cv2

        img = self.static.copy()
        pts = self.exec_px[: index + 1]
        if len(pts) > 1:
            cv2.polylines(img, [pts], False, style.EXECUTED_RGB, self.line, cv2.LINE_AA)
        if len(self.exec_px):
            cv2.circle(img, tuple(self.exec_px[0]), self.line + 2, style.START_RGB, -1, cv2.LINE_AA)
            c = self.exec_px[min(index, len(self.exec_px) - 1)]
            if heading is not None:  # forward = (-sin h, -cos h) in (x, z)
                tip = (
                    int(c[0] - math.sin(heading) * 5 * self.line),
                    int(c[1] - math.cos(heading) * 5 * self.line),
                )
                cv2.arrowedLine(
                    img, tuple(c), tip, (0, 0, 0), max(1, self.line - 1), cv2.LINE_AA, tipLength=0.4
                )
            cv2.circle(img, tuple(c), self.line + 2, style.EXECUTED_RGB, -1, cv2.LINE_AA)
            cv2.circle(img, tuple(c), self.line + 2, (255, 255, 255), 1, cv2.LINE_AA)
        return img

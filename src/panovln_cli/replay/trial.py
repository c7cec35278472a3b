"""Robot trial replay (DESIGN §4.4): a timeline of policy requests → responses (waits), motion
segments and the stationary gaps (pauses > 1 s in red), next to the odometry path.

The metrics in the title are those of ``panovln metrics --realworld`` (``metrics/realworld.py``), over
the same parsed timeline (``trial_log.parse_trial``).
A ``request`` event may carry ``"frame"``: the observation sent with it (an image path relative
to the trial log's folder); then up to ``markers`` of them are shown in a row, numbered like the
markers placed on the odometry path at the pose of their request (the real-world case figure).
Odometry ``position`` is ``[x, y, z]``: with ``frame="auto"`` the vertical axis is whichever of
y / z varies least over the trial (y for habitat-style simulated robots, z for Go2 odometry);
``"y-up"`` / ``"z-up"`` force it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..errors import DataError
from ..trial_log import TrialTimeline, parse_trial, read_trial
from . import style

Frame = Literal["auto", "y-up", "z-up"]
WAIT_COLOR = "#e67e22"
MOTION_COLOR = style.hexcolor(style.EXECUTED_RGB)
PAUSE_COLOR = "#d62728"
GAP_COLOR = "#c8c8c8"


def plane_axes(poses: np.ndarray, frame: Frame = "auto") -> tuple[int, int, str]:
    """(horizontal axis a, horizontal axis b, which is up) for the odometry plot."""
    if frame == "y-up":
        return 0, 2, "y"
    if frame == "z-up":
        return 0, 1, "z"
    if len(poses) < 2:
        return 0, 2, "y"
    spread = np.ptp(poses, axis=0)
    return (0, 2, "y") if spread[1] <= spread[2] else (0, 1, "z")


def pose_at(tl: TrialTimeline, t: float) -> np.ndarray | None:
    """The last odometry pose at or before ``t`` (the first one if none is earlier)."""
    if not len(tl.poses):
        return None
    i = int(np.searchsorted(tl.pose_t, t, side="right")) - 1
    return tl.poses[max(0, i)]


def _load_frames(tl: TrialTimeline, folder: Path, n: int) -> list[tuple[int, Any, float, np.ndarray]]:
    import imageio.v3 as iio

    if not tl.frames:
        return []
    pick = np.unique(np.round(np.linspace(0, len(tl.frames) - 1, min(n, len(tl.frames)))).astype(int))
    out = []
    for num, i in enumerate(pick, 1):
        k, t, rel = tl.frames[i]
        p = Path(rel) if Path(rel).is_absolute() else folder / rel
        if not p.is_file():
            raise DataError(
                f"observation frame of call {k} not found: {p}",
                where=str(p),
                fix="keep the frames next to the trial log (request 'frame' paths are relative to it)",
            )
        out.append((num, k, t, np.asarray(iio.imread(p))[..., :3]))
    return out


def _draw_timeline(ax: Any, tl: TrialTimeline) -> int:
    """Policy waits, motion and stops over time; returns the number of pauses."""
    from matplotlib.patches import Patch

    from ..metrics.realworld import PAUSE_THRESHOLD_S

    rows = {"policy wait": 2, "motion": 1, "stationary": 0}
    waits = [(tq, (tr if tr is not None else tl.t1) - tq) for _, tq, tr, _, _ in tl.calls]
    ax.broken_barh(waits, (2 - 0.35, 0.7), facecolors=WAIT_COLOR)
    for k, tq, _tr, _, ex in tl.calls:
        label = f"{k}" if ex is None else f"{k}:{ex}"
        ax.text(tq, 2.42, label, fontsize=7, ha="left", va="bottom", color="#6b3a0a")
    ax.broken_barh([(a, b - a) for a, b in tl.motions], (1 - 0.35, 0.7), facecolors=MOTION_COLOR)
    pauses = [(a, b - a) for a, b in tl.gaps if b - a > PAUSE_THRESHOLD_S]
    short = [(a, b - a) for a, b in tl.gaps if b - a <= PAUSE_THRESHOLD_S]
    ax.broken_barh(short, (0 - 0.35, 0.7), facecolors=GAP_COLOR)
    ax.broken_barh(pauses, (0 - 0.35, 0.7), facecolors=PAUSE_COLOR)
    ax.set_yticks(list(rows.values()))
    ax.set_yticklabels(list(rows.keys()))
    ax.set_ylim(-0.7, 2.9)
    ax.set_xlim(tl.t0, tl.t1 + 1e-9)
    ax.set_xlabel("time since start (s)")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(
        handles=[
            Patch(color=WAIT_COLOR, label="request → response (call:executed)"),
            Patch(color=MOTION_COLOR, label="motion"),
            Patch(color=PAUSE_COLOR, label=f"pause > {PAUSE_THRESHOLD_S:g} s"),
            Patch(color=GAP_COLOR, label="short stop"),
        ],
        loc="upper center",
        bbox_to_anchor=(0.5, -0.13),
        ncol=4,
        fontsize=8,
        frameon=False,
    )
    return len(pauses)


def _draw_headings(ax2: Any, tl: TrialTimeline, a: int, b: int, up: str) -> None:
    """About a dozen heading arrows along the odometry path."""
    P = tl.poses
    ok = np.isfinite(tl.yaws)
    if ok.any():
        step = max(1, int(ok.sum() // 12))
        idx = np.flatnonzero(ok)[::step]
        L = 0.06 * max(float(np.ptp(P[:, a])), float(np.ptp(P[:, b])), 1.0)
        y = tl.yaws[idx]
        if up == "z":  # odometry: yaw counter-clockwise from +x
            dx, dy = np.cos(y), np.sin(y)
        else:  # habitat: heading 0 along -Z, positive left
            dx, dy = -np.sin(y), -np.cos(y)
        ax2.quiver(
            P[idx, a],
            P[idx, b],
            dx * L,
            dy * L,
            angles="xy",
            scale_units="xy",
            scale=1,
            color="#333333",
            width=0.006,
        )


def _draw_odometry(ax2: Any, tl: TrialTimeline, frame: Frame, shots: list) -> None:
    """The odometry path (start, end, headings) with the numbered frame markers."""
    from matplotlib.lines import Line2D

    a, b, up = plane_axes(tl.poses, frame)
    if len(tl.poses):
        P = tl.poses
        ax2.plot(P[:, a], P[:, b], color=MOTION_COLOR, lw=style.LINE_WIDTH, solid_capstyle="round")
        ax2.plot([P[0, a]], [P[0, b]], "o", color="black", ms=8, label="start")
        ax2.plot([P[-1, a]], [P[-1, b]], "s", color=MOTION_COLOR, mec="black", ms=8, label="end")
        _draw_headings(ax2, tl, a, b, up)
        if up == "y":
            ax2.invert_yaxis()  # +Z downwards, as in the simulator's maps
        ax2.legend(
            handles=[
                Line2D([], [], color=MOTION_COLOR, lw=style.LINE_WIDTH, label="odometry path"),
                Line2D([], [], color="black", marker="o", lw=0, label="start"),
                Line2D([], [], color=MOTION_COLOR, marker="s", mec="black", lw=0, label="end"),
            ],
            fontsize=7,
            loc="best",
        )
        for num, _k, t, _img in shots:
            q = pose_at(tl, t)
            ax2.plot([q[a]], [q[b]], "o", ms=13, color="white", mec="black", mew=1.2, zorder=6)
            ax2.text(q[a], q[b], str(num), ha="center", va="center", fontsize=7, fontweight="bold", zorder=7)
    else:
        ax2.text(0.5, 0.5, "no pose events", ha="center", va="center", transform=ax2.transAxes)
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set_xlabel("x (m)")
    ax2.set_ylabel(("z" if up == "y" else "y") + " (m)")
    ax2.set_title("odometry", fontsize=style.FONT_SIZE)
    ax2.grid(alpha=0.3)


def _draw_header(fig: Any, trial: Path, m: Any, FH: float) -> None:
    """Title (trial, setting, end, judgement), the metrics line and the instruction."""
    head = f"trial {trial.name}"
    if m.setting:
        head += f" · {m.setting}"
    if m.reason:
        head += f" · end: {m.reason}"
    if m.success is not None:
        head += f" · {'success' if m.success else 'failure'}"
    if m.ne is not None:
        head += f" · NE {m.ne:.2f} m"
    lat = "n/a" if m.Latency is None else f"{m.Latency:.2f} s"
    sub = (
        f"Time {m.Time:.1f} s   Speed {m.Speed:.1f} cm/s   Wait {m.Wait:.1f} %   Pauses {m.Pauses}   "
        f"Calls {m.Calls}   Latency {lat}"
    )
    fig.text(0.07, 1 - 0.2 / FH, head, fontsize=11, fontweight="bold", va="top")
    fig.text(0.07, 1 - 0.43 / FH, sub, fontsize=9, family="monospace", va="top")
    if m.instruction:
        instr = m.instruction if len(m.instruction) < 150 else m.instruction[:147] + "…"
        fig.text(0.07, 1 - 0.63 / FH, f"“{instr}”", fontsize=8.5, style="italic", va="top")


def _draw_shots(fig: Any, shots: list, markers: int, FH: float) -> None:
    """The numbered observation frames along the bottom."""
    for j, (num, k, t, img) in enumerate(shots):
        w_in = (13.0 - 0.9 - 0.3 - 0.15 * (markers - 1)) / max(markers, 1)
        h_in = min(1.8, w_in * img.shape[0] / max(img.shape[1], 1))
        axp = fig.add_axes([(0.9 + j * (w_in + 0.15)) / 13.0, 0.15 / FH, w_in / 13.0, h_in / FH])
        axp.imshow(img)
        axp.set_xticks([])
        axp.set_yticks([])
        axp.set_title(f"call {k} · t = {t:.1f} s", fontsize=8, pad=2)
        axp.text(
            0.012,
            0.96,
            str(num),
            transform=axp.transAxes,
            ha="left",
            va="top",
            fontsize=10,
            fontweight="bold",
            bbox={"boxstyle": "circle,pad=0.25", "facecolor": "white", "edgecolor": "black"},
        )


def render_trial(
    path: str | Path, trial: str | Path, *, frame: Frame = "auto", dpi: int = 120, markers: int = 4
) -> dict:
    """Write the trial figure; returns ``{"path", "metrics", "pauses"}``."""
    from ..metrics.realworld import timeline_metrics

    trial = Path(trial)
    tl = parse_trial(read_trial(trial), str(trial))
    m = timeline_metrics(tl, str(trial))

    shots = _load_frames(tl, trial.parent, markers)
    strip_h = 2.2 if shots else 0.0
    FH = 4.6 + strip_h
    fig = style.new_figure(13.0, FH, dpi=dpi)
    gs = fig.add_gridspec(
        1,
        2,
        width_ratios=[2.4, 1.0],
        left=0.07,
        right=0.98,
        top=1 - 0.92 / FH,
        bottom=(strip_h + 0.64) / FH,
        wspace=0.18,
    )
    pauses = _draw_timeline(fig.add_subplot(gs[0, 0]), tl)
    _draw_odometry(fig.add_subplot(gs[0, 1]), tl, frame, shots)
    _draw_header(fig, trial, m, FH)
    _draw_shots(fig, shots, markers, FH)
    out = style.save_figure(fig, path)
    return {"path": out, "metrics": m, "pauses": pauses, "timeline": tl, "frames": len(shots)}

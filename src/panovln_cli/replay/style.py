"""One palette and figure helpers for every replay figure (Agg backend only, never pyplot).

Executed paths are blue and reference paths green in every figure, map and video frame.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

EXECUTED_RGB = (31, 90, 230)  # blue: the path the agent executed
REFERENCE_RGB = (34, 160, 60)  # green: the reference path
GOAL_RGB = (214, 39, 40)  # red: goal and its success circle
START_RGB = (20, 20, 20)  # black: start
WALKABLE_RGB = (236, 236, 232)
BLOCKED_RGB = (120, 120, 120)
MARKER_FACE_RGB = (255, 255, 255)
ERP_COLOR = "#1f5ae6"  # ERP series in plots (same blue family)
PERSPECTIVE_COLOR = "#e67e22"  # perspective series in plots
SERIES_COLORS = ("#1f5ae6", "#e67e22", "#22a03c", "#d62728", "#7b3fb5", "#8c564b", "#e377c2", "#17becf")
HEAT_CMAP = "jet"

LINE_WIDTH = 2.6
FONT_SIZE = 10


def hexcolor(rgb: tuple[int, int, int]) -> str:
    return "#" + "".join(f"{int(c):02x}" for c in rgb)


def mpl_rgb(rgb: tuple[int, int, int]) -> tuple[float, float, float]:
    return tuple(c / 255.0 for c in rgb)  # type: ignore[return-value]


def new_figure(width_in: float, height_in: float, dpi: int = 120):
    """A matplotlib Figure on the Agg canvas (never touches pyplot or the global backend)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    fig.patch.set_facecolor("white")
    return fig


def save_figure(fig: Any, path: str | Path) -> Path:
    """Render and write the PNG atomically at the figure's dpi (no tight bbox: pixel maps stay exact)."""
    import io

    from ..fileio import atomic_write_bytes

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fig.dpi, facecolor=fig.get_facecolor())
    return atomic_write_bytes(path, buf.getvalue())


def figure_to_rgb(fig: Any):
    """The rendered figure as an (H, W, 3) uint8 array."""
    import numpy as np

    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def data_to_image_px(fig: Any, ax: Any, xy):
    """Data coordinates of ``ax`` -> (col, row) pixel coordinates in the saved PNG."""
    import numpy as np

    fig.canvas.draw()
    disp = ax.transData.transform(np.atleast_2d(np.asarray(xy, dtype=float)))
    height = fig.bbox.height
    return np.stack([disp[:, 0], height - disp[:, 1]], axis=1)


def write_csv(path: str | Path, header: list[str], rows: list[list[Any]]) -> Path:
    import csv
    import io

    from ..fileio import atomic_write_text

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in r])
    return atomic_write_text(path, buf.getvalue())

"""Episode videos: one frame per recorded position — the panorama re-rendered from the pose,
the map inset (executed blue, reference green) in the top-right (behind-the-agent) corner, and a
band with the step, the executed action and the active policy call: its planned actions, the
executed prefix length E (CGE / fixed / random) and the per-position uncertainty as bars.

Encoding uses imageio-ffmpeg's bundled ffmpeg (H.264, yuv420p); frame sides are multiples of 16.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..actions import ACTIONS
from ..errors import MissingDependencyError
from ..rundir import EpisodeRecord

_GLYPH = {"forward": "F", "left": "L", "right": "R", "stop": "S"}
_GLYPH_RGB = {
    "forward": (31, 90, 230),
    "left": (230, 126, 34),
    "right": (123, 63, 181),
    "stop": (214, 39, 40),
}


def _round16(x: float) -> int:
    return max(16, int(math.ceil(x / 16.0)) * 16)


def frame_size(erp_height: int) -> tuple[int, int]:
    """(width, height) of a video frame for panoramas ``erp_height`` tall (W = 2H)."""
    w = _round16(2 * erp_height)
    return w, _round16(erp_height + band_height(erp_height))


def band_height(erp_height: int) -> int:
    return max(96, int(round(erp_height / 3.0)))


def _text(
    img: np.ndarray, s: str, org: tuple[int, int], scale: float, color=(20, 20, 20), thick: int = 1
) -> None:
    import cv2

    cv2.putText(img, s, org, cv2.FONT_HERSHEY_SIMPLEX, scale, color, thick, cv2.LINE_AA)


def annotate_band(
    width: int, height: int, rec: EpisodeRecord, index: int, strategy: str, max_u: float
) -> np.ndarray:
    """The annotation band for position ``index`` (RGB uint8, ``height`` × ``width``)."""
    import cv2

    band = np.full((height, width, 3), 250, dtype=np.uint8)
    s = height / 160.0  # layout scale
    n = len(rec.positions)
    act = (
        ACTIONS[rec.actions[index]]
        if index < len(rec.actions)
        else ("(end)" if not rec.stop_called else "stop")
    )
    d = rec.geodesic_to_goal[index]
    dist = "inf" if not math.isfinite(d) else f"{d:.2f} m"
    _text(
        band,
        f"episode {rec.episode_id}   step {index}/{n - 1}   next: {act}   to goal: {dist}",
        (int(10 * s), int(24 * s)),
        0.55 * s,
        thick=max(1, int(round(1.2 * s))),
    )
    found = rec.plan_at(index)
    if found is None:
        _text(band, "no policy call yet", (int(10 * s), int(60 * s)), 0.5 * s, (90, 90, 90))
        return band
    k, plan = found
    words = list(plan["actions"])
    unc = [float(u) for u in plan.get("uncertainty", [])] + [math.nan] * max(
        0, len(words) - len(plan.get("uncertainty", []))
    )
    executed = int(plan["executed"])
    pos_in_plan = index - int(plan["step"])
    lat = plan.get("latency_s")
    head = f"call {k + 1}/{len(rec.plans)} at step {plan['step']}:  "
    head += f"{strategy} executes E = {executed} of H = {len(words)}"
    if lat is not None:
        head += f"   latency {float(lat):.2f} s"
    _text(band, head, (int(10 * s), int(50 * s)), 0.5 * s, (40, 40, 40))
    # one cell per planned action: glyph, uncertainty bar; executed prefix framed, current filled
    H = max(1, len(words))
    x0, x1 = int(10 * s), width - int(10 * s)
    cell = (x1 - x0) / H
    bar_top, bar_bot = int(62 * s), int(height - 34 * s)
    for i, w in enumerate(words):
        cx0 = int(x0 + i * cell) + 1
        cx1 = int(x0 + (i + 1) * cell) - 2
        rgb = _GLYPH_RGB.get(w, (0, 0, 0))
        if i < executed:
            cv2.rectangle(band, (cx0, bar_top - 2), (cx1, height - int(6 * s)), (205, 222, 255), -1)
        if i == pos_in_plan:
            cv2.rectangle(
                band, (cx0, bar_top - 2), (cx1, height - int(6 * s)), (30, 30, 30), max(1, int(2 * s))
            )
        u = unc[i] if i < len(unc) else math.nan
        if math.isfinite(u) and max_u > 0:
            hbar = int((bar_bot - bar_top) * min(1.0, u / max_u))
            cv2.rectangle(band, (cx0 + 3, bar_bot - hbar), (cx1 - 3, bar_bot), (120, 120, 120), -1)
        _text(
            band,
            _GLYPH.get(w, "?"),
            (int(cx0 + cell / 2 - 7 * s), int(height - 12 * s)),
            0.6 * s,
            rgb,
            max(1, int(round(1.6 * s))),
        )
    _text(band, "u", (x1 - int(4 * s), bar_top + int(8 * s)), 0.35 * s, (90, 90, 90))
    return band


def compose_frame(
    pano: np.ndarray, inset: np.ndarray | None, band: np.ndarray, size: tuple[int, int]
) -> np.ndarray:
    """Panorama on top, band below, inset pasted in the panorama's top-right corner."""
    import cv2

    W, Hf = size
    frame = np.full((Hf, W, 3), 250, dtype=np.uint8)
    ph, pw = pano.shape[:2]
    if pw != W:
        pano = cv2.resize(pano, (W, int(round(ph * W / pw))), interpolation=cv2.INTER_AREA)
        ph = pano.shape[0]
    ph = min(ph, Hf - band.shape[0])
    frame[:ph] = pano[:ph]
    bh = min(band.shape[0], Hf - ph)
    frame[ph : ph + bh] = band[:bh, :W]
    if inset is not None:
        ih, iw = inset.shape[:2]
        ih, iw = min(ih, ph - 8), min(iw, W - 8)
        y0, x0 = 4, W - iw - 4
        frame[y0 - 2 : y0 + ih + 2, x0 - 2 : x0 + iw + 2] = 255
        frame[y0 : y0 + ih, x0 : x0 + iw] = inset[:ih, :iw]
    return frame


class Mp4Writer:
    """Streams RGB frames to an H.264 mp4 through imageio-ffmpeg's bundled binary (written to a
    temp name, renamed on success)."""

    def __init__(self, path: str | Path, size: tuple[int, int], fps: float):
        try:
            import imageio_ffmpeg
        except ImportError as exc:  # pragma: no cover - a base dependency
            raise MissingDependencyError(
                "imageio-ffmpeg", install="pip install imageio-ffmpeg", purpose="mp4 replays"
            ) from exc
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = self.path.with_name(f".{self.path.stem}.tmp{self.path.suffix}")
        self.size = size
        self.count = 0
        self._gen = imageio_ffmpeg.write_frames(
            str(self.tmp),
            size,
            fps=fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            quality=6,
            macro_block_size=16,
            ffmpeg_log_level="error",
            output_params=["-preset", "veryfast"],
        )
        self._gen.send(None)

    def write(self, frame: np.ndarray) -> None:
        if frame.shape[:2] != (self.size[1], self.size[0]):
            raise ValueError(f"frame {frame.shape[:2]} != {(self.size[1], self.size[0])}")
        self._gen.send(np.ascontiguousarray(frame, dtype=np.uint8))
        self.count += 1

    def close(self) -> Path:
        import os

        self._gen.close()
        os.replace(self.tmp, self.path)
        return self.path

    def abort(self) -> None:
        try:
            self._gen.close()
        finally:
            if self.tmp.exists():
                self.tmp.unlink()


def write_episode_video(
    path: str | Path,
    rec: EpisodeRecord,
    panoramas: Iterable[np.ndarray],
    headings: Sequence[float],
    map_raster: Any | None,
    *,
    erp_height: int,
    fps: float,
    strategy: str = "CGE",
    progress: Callable[[int, int, str], None] | None = None,
) -> dict:
    """Encode one frame per recorded position; returns ``{"path", "frames", "size", "timing"}``
    (``timing``: seconds spent obtaining panoramas — the rendering —, drawing overlays, encoding)."""
    import time

    size = frame_size(erp_height)
    bh = size[1] - erp_height
    all_u = [float(u) for p in rec.plans for u in p.get("uncertainty", []) if math.isfinite(float(u))]
    max_u = max(all_u) if all_u else 1.0
    n = len(rec.positions)
    timing = {"panoramas_s": 0.0, "overlays_s": 0.0, "encode_s": 0.0}
    writer = Mp4Writer(path, size, fps)
    try:
        it = iter(panoramas)
        i = 0
        while True:
            t0 = time.perf_counter()
            pano = next(it, None)
            t1 = time.perf_counter()
            if pano is None:
                break
            inset = map_raster.frame(i, headings[i]) if map_raster is not None else None
            band = annotate_band(size[0], bh, rec, i, strategy, max_u)
            frame = compose_frame(pano, inset, band, size)
            t2 = time.perf_counter()
            writer.write(frame)
            timing["panoramas_s"] += t1 - t0
            timing["overlays_s"] += t2 - t1
            timing["encode_s"] += time.perf_counter() - t2
            i += 1
            if progress:
                progress(i, n, "frames")
        t3 = time.perf_counter()
        out = writer.close()
        timing["encode_s"] += time.perf_counter() - t3
    except BaseException:
        writer.abort()
        raise
    return {"path": out, "frames": writer.count, "size": size, "timing": timing}


def count_frames(path: str | Path) -> int:
    """Decoded frame count of a video (imageio-ffmpeg's exact counter)."""
    import imageio_ffmpeg

    return int(imageio_ffmpeg.count_frames_and_secs(str(path))[0])

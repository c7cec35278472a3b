"""What the geometry encoder is fed: its input size (DA² within its inference pixel range, DAP cut to
multiples of 16), the size a policy wants its current panorama rendered at, and the encoder's input itself
(the full RGB panorama, the simulator's range for ``encoder: depth``, or the RGB panorama its range network
reads with ``geometry.range_from_rgb``). Appendix A: the encoder sees the uncropped current panorama at 1036×518.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import erp
from ..errors import DataError
from .image_checks import check_rgb, is_erp

# DA-2 configs/infer.json "inference": SphereViT.forward rescales every image to this many pixels
DA2_MIN_PIXELS = 580000
DA2_MAX_PIXELS = 620000
DA2_PATCH = 14
RGB_GEOMETRY_ENCODERS = ("panovggt", "unik3d", "da2", "dap")


def da2_input_size(size: tuple[int, int]) -> tuple[int, int]:
    """The size DA²'s own inference feeds its ViT for a ``size`` (W, H) panorama (``SphereViT.forward``:
    pixels clamped to [DA2_MIN_PIXELS, DA2_MAX_PIXELS], sides rounded up to multiples of 14), kept
    2:1 for a panorama: 1036×518 → 1092×546 (596,232 px, DA²'s own sphere size)."""
    w, h = int(size[0]), int(size[1])
    target = min(DA2_MAX_PIXELS, max(DA2_MIN_PIXELS, w * h))
    factor = math.sqrt(target / (w * h))
    h_new = math.ceil(int(h * factor) / DA2_PATCH) * DA2_PATCH
    w_new = 2 * h_new if w == 2 * h else math.ceil(int(w * factor) / DA2_PATCH) * DA2_PATCH
    if w_new * h_new > DA2_MAX_PIXELS:  # rounding up overshot: one patch row less
        h_new -= DA2_PATCH
        w_new = 2 * h_new if w == 2 * h else w_new
    return w_new, h_new


def geometry_input_size(geometry_cfg: Any) -> tuple[int, int]:
    """(W, H) the geometry encoder actually takes: ``geometry.input_size`` (PanoVGGT, UniK3D, depth),
    within DA²'s inference pixel range for ``da2`` (:func:`da2_input_size`), cut to multiples of
    16 for ``dap`` (DINOv3 ViT-L/16)."""
    w, h = (int(v) for v in geometry_cfg.input_size)
    if geometry_cfg.encoder == "da2":
        return da2_input_size((w, h))
    if geometry_cfg.encoder == "dap":
        return w // 16 * 16, h // 16 * 16
    return w, h


def current_render_size(cfg: Any) -> tuple[int, int] | None:
    """(W, H) a policy (``PolicyConfig``) wants its current panorama rendered at, or ``None`` (the
    simulator's / camera's own size will do).

    With an RGB geometry encoder on an ERP observation: the larger of the encoder's input size
    (PanoVGGT 1036×518, Appendix A) and the current ERP size (960×480) — the encoder gets a render
    at its own size instead of an upsampled 960×480 one, and the VLM's current image is downsized
    from the same render. Training frames and evaluation renders both follow it (:func:`render_height`).
    """
    geo = getattr(cfg, "geometry", None)
    if cfg.observation != "erp" or geo is None or geo.encoder not in RGB_GEOMETRY_ENCODERS:
        return None
    cur = tuple(int(v) for v in cfg.current_erp_size)
    enc = geometry_input_size(geo)
    return enc if enc[1] > cur[1] else cur


def render_height(sim_height: int, size: tuple[int, int] | None) -> int:
    """ERP height to render at: ``sim.erp_height``, raised to a declared render ``size`` (W, H)."""
    return max(int(sim_height), int(size[1])) if size else int(sim_height)


def geometry_image(img: np.ndarray, geometry_cfg: Any, depth: np.ndarray | None = None) -> np.ndarray:
    """The geometry encoder's input: the full panorama resized to the encoder's input size
    (:func:`geometry_input_size`, W × H; no resize when it arrives at that size) — the RGB one, or
    for ``encoder: depth`` the range panorama ``depth`` (float32 metres), or with
    ``geometry.range_from_rgb`` the full RGB panorama as it is (the range network predicts its range)."""
    w, h = geometry_input_size(geometry_cfg)
    if geometry_cfg.encoder == "depth" and getattr(geometry_cfg, "range_from_rgb", None):
        img = check_rgb(img, "current observation")  # its range network resizes it (policy/range_estimator.py)
        if not is_erp(img):
            raise DataError(f"the range network sees the full panorama (W = 2H), got {img.shape[1]}x{img.shape[0]}",
                            where="policy.geometry.range_from_rgb", fix="pass the uncropped current ERP")
        return img
    if geometry_cfg.encoder == "depth":
        from .geometry import depth_input

        if depth is None:
            raise DataError("the depth geometry encoder needs the current depth panorama, none was given",
                            where="policy.geometry.encoder",
                            fix="evaluate in a simulator (it renders depth for this policy); an RGB-only source "
                                "such as the robot camera needs an RGB encoder (panovggt)")
        if depth.ndim != 2 or depth.shape[1] != 2 * depth.shape[0]:
            raise DataError(f"the depth panorama must be (H, 2H), got {depth.shape}", where="current depth")
        return depth_input(depth, (int(w), int(h)))
    return erp.resize(check_rgb(img, "current observation"), int(w), int(h))

"""The two checks every policy image goes through: an RGB uint8 array, and whether it is an ERP (W = 2H)."""

from __future__ import annotations

import numpy as np

from ..errors import DataError


def is_erp(img: np.ndarray) -> bool:
    return img.ndim == 3 and img.shape[1] == 2 * img.shape[0]


def check_rgb(img: np.ndarray, what: str) -> np.ndarray:
    img = np.asarray(img)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise DataError(f"{what} must be an RGB uint8 array (H, W, 3), got {img.dtype} {img.shape}",
                        where="PolicyInput", fix="pass the simulator/camera RGB image")
    return img

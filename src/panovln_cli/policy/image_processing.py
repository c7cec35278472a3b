"""The VLM's image processor for one image: the Qwen2-VL resize → rescale → normalise → patchify,
re-implemented bit-identically where the processor's sizes are known (no generic HF processor on the
hot path), with the HF processor as the fallback; and the merged-token grid an image size gives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


class MergedGrid:
    """Rows and columns of merged tokens of an image with ``grid_thw`` patches and ``merge_size``."""

    grid_thw: tuple[int, int, int]
    merge_size: int

    @property
    def rows(self) -> int:
        return self.grid_thw[1] // self.merge_size

    @property
    def cols(self) -> int:
        return self.grid_thw[2] // self.merge_size


@dataclass
class ProcessedImage(MergedGrid):
    pixel_values: Any  # torch.Tensor (n_patches, C·T·p·p)
    grid_thw: tuple[int, int, int]
    merge_size: int

    @property
    def num_tokens(self) -> int:
        t, h, w = self.grid_thw
        return t * h * w // (self.merge_size ** 2)


def process_image(image_processor: Any, img: np.ndarray) -> ProcessedImage:
    """The model's image processor on one image: :func:`fast_process_image` where it reproduces the
    processor exactly (the Qwen2-VL PIL image processor with its standard steps), else the processor."""
    if _fast_ok(image_processor, img):
        return fast_process_image(image_processor, img)
    return hf_process_image(image_processor, img)


def hf_process_image(image_processor: Any, img: np.ndarray) -> ProcessedImage:
    """Run the generic HF image processor on one image."""
    out = image_processor(images=[img], return_tensors="pt")
    grid = tuple(int(x) for x in out["image_grid_thw"][0].tolist())
    return ProcessedImage(out["pixel_values"], grid, int(image_processor.merge_size))


def _fast_ok(ip: Any, img: np.ndarray) -> bool:
    if type(ip).__name__ != "Qwen2VLImageProcessorPil":
        return False
    if not (getattr(ip, "do_resize", False) and getattr(ip, "do_rescale", False) and getattr(ip, "do_normalize", False)):
        return False
    if getattr(ip, "min_pixels", None) is not None or getattr(ip, "max_pixels", None) is not None:
        return False  # legacy overrides of size: leave them to the processor
    return isinstance(img, np.ndarray) and img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3


def _size_limits(ip: Any) -> tuple[int, int]:
    size = ip.size
    if isinstance(size, dict):
        return int(size["shortest_edge"]), int(size["longest_edge"])
    return int(size.shortest_edge), int(size.longest_edge)


_CHANNEL_OFFSETS = np.arange(3, dtype=np.intp) * 256
_TABLES: dict[tuple, np.ndarray] = {}


def _normalised_table(ip: Any) -> np.ndarray:
    """The normalised value of every uint8 level per channel, flat (channel c's 256 values at
    ``256·c``): the same float64 rescale, float32 cast, ``(x − mean) / std`` in float32 as on the
    image, so looking a pixel up gives the bits computing it would."""
    key = (float(ip.rescale_factor), tuple(float(v) for v in ip.image_mean), tuple(float(v) for v in ip.image_std))
    table = _TABLES.get(key)
    if table is None:
        mean = np.asarray(ip.image_mean, dtype=np.float32)
        std = np.asarray(ip.image_std, dtype=np.float32)
        levels = (np.arange(256, dtype=np.float64) * ip.rescale_factor).astype(np.float32)
        table = _TABLES[key] = np.ascontiguousarray(((levels[:, None] - mean) / std).T).ravel()
    return table


def fast_process_image(ip: Any, img: np.ndarray) -> ProcessedImage:
    """What ``Qwen2VLImageProcessorPil`` makes of one RGB uint8 (H, W, 3) image, without its generic
    machinery: ``smart_resize`` to multiples of patch·merge (PIL, the processor's resample filter),
    ``x·rescale_factor`` in float64 cast to float32, ``(x − mean) / std`` in float32 (looked up per
    uint8 level, :func:`_normalised_table`), and the same patch layout (merge-window order, the
    frame repeated ``temporal_patch_size`` times). Bit-identical
    ``pixel_values`` (tests/policy/test_inputs.py checks it)."""
    import torch
    from PIL import Image
    from transformers.models.qwen2_vl.image_processing_pil_qwen2_vl import smart_resize

    p, m, t = int(ip.patch_size), int(ip.merge_size), int(ip.temporal_patch_size)
    lo, hi = _size_limits(ip)
    h, w = img.shape[:2]
    rh, rw = smart_resize(h, w, factor=p * m, min_pixels=lo, max_pixels=hi)
    if (rh, rw) != (h, w):
        img = np.asarray(Image.fromarray(np.ascontiguousarray(img)).resize((rw, rh), resample=int(ip.resample)))
    x = _normalised_table(ip)[img + _CHANNEL_OFFSETS]  # = ((img·rescale in float64 → float32) − mean) / std
    gh, gw = rh // p, rw // p
    x = x.reshape(gh // m, m, p, gw // m, m, p, 3).transpose(0, 3, 1, 4, 6, 2, 5)  # (gh/m, gw/m, m, m, C, p, p)
    x = np.broadcast_to(x[:, :, :, :, :, None], (*x.shape[:5], t, p, p))
    flat = np.ascontiguousarray(x).reshape(gh * gw, 3 * t * p * p)
    return ProcessedImage(torch.from_numpy(flat), (1, gh, gw), m)


def token_grid(image_processor: Any, width: int, height: int) -> tuple[int, int]:
    """(rows, cols) of merged tokens the processor makes of a ``width × height`` image."""
    from transformers.models.qwen2_vl.image_processing_pil_qwen2_vl import smart_resize

    ip = image_processor
    size = ip.size if isinstance(ip.size, dict) else {"shortest_edge": ip.size.shortest_edge,
                                                       "longest_edge": ip.size.longest_edge}
    f = ip.patch_size * ip.merge_size
    h, w = smart_resize(height, width, f, size["shortest_edge"], size["longest_edge"])
    return h // f, w // f

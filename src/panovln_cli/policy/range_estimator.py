"""A frozen RGB → range network in front of the ``depth`` geometry encoder (``policy.geometry.range_from_rgb``).

The ``depth`` encoder reads a range panorama. In a simulator that is the rendered depth; a robot's RGB
camera has none. With ``range_from_rgb`` set to a file written by ``panovln train --geometry-pretrain``
(the tiny PanoVGGT aggregator + its per-patch depth head, e.g.
``checkpoints/panovggt-tiny-depth/panovggt-tiny-depth.safetensors``), the range comes from the current RGB
panorama instead: resized to the estimator's input size the way its pretraining data was (cv2
INTER_AREA), predicted, clamped to ``[DEPTH_MIN_M, DEPTH_MAX_M]``, and fed to the unchanged depth
featuriser. The estimator is frozen (eval mode, no gradients) like every geometry encoder of the
paper, and it is not part of the policy's weights: the checkpoint references its file.

The network itself (:func:`build_depth_model`: the aggregator + a per-patch head that maps each token to
the log ranges of its ``patch²`` pixels) is trained by :mod:`panovln_cli.training.geometry_pretrain` and
stored by :func:`save_depth_model` as one safetensors file (``aggregator.*``, which
``panovggt_loader.load_panovggt`` also reads, + ``depth_head.*``).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, DataError
from ..fileio import atomic_write_bytes

FORMAT = "panovln-panovggt-depth"  # the safetensors metadata of a range network
DEPTH_MIN_M = 0.05  # log-range floor of targets and predictions
FIX = ("set policy.geometry.range_from_rgb to a range network written by 'panovln train --geometry-pretrain' "
       "(e.g. checkpoints/panovggt-tiny-depth/panovggt-tiny-depth.safetensors), or leave it unset to read "
       "the simulator's depth")


def build_depth_model(agg_cfg: Any, init_log_depth: float = 0.0):
    """``nn.ModuleDict(aggregator=Aggregator, depth_head=Sequential(norm, proj))``; ``proj`` maps a patch
    token to the log ranges of its ``patch²`` pixels (bias = ``init_log_depth``)."""
    from collections import OrderedDict

    from torch import nn

    from .panovggt import Aggregator

    d, p2 = agg_cfg.feature_dim, agg_cfg.patch_size ** 2
    head = nn.Sequential(OrderedDict(norm=nn.LayerNorm(d), proj=nn.Linear(d, p2)))
    nn.init.trunc_normal_(head.proj.weight, std=0.02)
    nn.init.constant_(head.proj.bias, float(init_log_depth))
    return nn.ModuleDict({"aggregator": Aggregator(agg_cfg), "depth_head": head})


def predict_log_depth(model: Any, images: Any):
    """``(B, 3, H, W)`` in [0, 1] → ``(B, H, W)`` predicted log range."""
    agg = model["aggregator"]
    p = agg.patch_size
    grid = agg.feature_grid(images)  # (B, C, hp, wp)
    b, _, hp, wp = grid.shape
    x = model["depth_head"](grid.flatten(2).transpose(1, 2))  # (B, hp·wp, p·p)
    return x.view(b, hp, wp, p, p).permute(0, 1, 3, 2, 4).reshape(b, hp * p, wp * p)


def rgb_tensor(rgb: np.ndarray, like: Any = None):
    """uint8 ``(B, H, W, 3)`` → ``(B, 3, H, W)`` in [0, 1], on the device and in the dtype of ``like`` (a tensor)."""
    import torch

    x = torch.from_numpy(np.ascontiguousarray(rgb)).permute(0, 3, 1, 2)
    if like is not None:
        return x.to(device=like.device, dtype=like.dtype).div_(255.0)
    return x.float().div_(255.0)


def predict_depth(model: Any, rgb: np.ndarray, batch_size: int = 32, progress: Any = None) -> np.ndarray:
    """uint8 ``(N, h, w, 3)`` at the model's input size → predicted range ``(N, h, w)`` float32 metres in
    [DEPTH_MIN_M, DEPTH_MAX_M] (eval mode, no gradients; ``progress(done, total, text)`` after each batch)."""
    import torch

    from .geometry import DEPTH_MAX_M

    like = next(model.parameters())
    was = model.training
    model.eval()
    out = []
    try:
        with torch.inference_mode():
            for i in range(0, len(rgb), batch_size):
                log_range = predict_log_depth(model, rgb_tensor(rgb[i:i + batch_size], like)).float()
                out.append(log_range.exp().clamp(DEPTH_MIN_M, DEPTH_MAX_M).cpu().numpy())
                if progress:
                    progress(min(i + batch_size, len(rgb)), len(rgb), "eval: predicting range")
    finally:
        model.train(was)
    return np.concatenate(out).astype(np.float32)


def save_depth_model(model: Any, path: str | Path, agg_cfg: Any) -> Path:
    """One safetensors file: ``aggregator.*`` (loadable by ``load_panovggt``) + ``depth_head.*``."""
    from safetensors.torch import save

    tensors = {k: v.detach().contiguous().cpu() for k, v in model.state_dict().items()}
    # one metadata key: safetensors writes several in hash order, and the same run must give the same bytes
    meta = {"panovln": json.dumps({"format": FORMAT, "panovggt_config": asdict(agg_cfg)}, sort_keys=True)}
    return atomic_write_bytes(path, save(tensors, metadata=meta))


def load_depth_model(path: str | Path, agg_cfg: Any = None):
    """The aggregator + depth head written by :func:`save_depth_model` (its own config unless given)."""
    from safetensors import safe_open
    from safetensors.torch import load_file

    from .panovggt import PanoVGGTConfig

    try:
        with safe_open(str(path), "pt") as f:
            meta = f.metadata() or {}
        state = load_file(str(path))
    except Exception as e:
        raise DataError(f"cannot read the pretrained geometry encoder: {e}", where=str(path)) from e
    if agg_cfg is None:
        raw = json.loads(meta.get("panovln", "{}")).get("panovggt_config")
        if not raw:
            raise DataError("the file holds no PanoVGGT config (not written by save_depth_model)", where=str(path),
                            fix="pass the aggregator config (e.g. PanoVGGTConfig.tiny())")
        agg_cfg = PanoVGGTConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()})
    model = build_depth_model(agg_cfg)
    model.load_state_dict(state, strict=True)
    return model


class RangeEstimator:
    """``predict(rgb)``: uint8 ``(B, H, W, 3)`` full panoramas → float32 range ``(B, h, w)`` in metres at the
    estimator's input size ``(w, h)``. A plain object, not an ``nn.Module``, so the depth encoder that
    holds it keeps its (empty) state dict: policy checkpoints stay the same with or without it."""

    def __init__(self, model: Any, source: str = ""):
        self.model = model.eval().requires_grad_(False)
        self.source = source
        agg = model["aggregator"]
        self.input_size = (int(agg.config.image_size[1]), int(agg.config.image_size[0]))  # (W, H)

    @classmethod
    def load(cls, path: str, device: Any = None, dtype: Any = None) -> RangeEstimator:
        if not os.path.isfile(path):
            raise DataError(f"range network not found: {path}", where="policy.geometry.range_from_rgb", fix=FIX)
        try:
            model = load_depth_model(path)
        except (DataError, RuntimeError, TypeError) as e:  # unreadable, no config, or other tensors
            what = e.what if isinstance(e, DataError) else str(e).splitlines()[0]
            raise DataError(f"not a range network ({path}): {what}", where="policy.geometry.range_from_rgb",
                            fix=FIX) from e
        return cls(model.to(device=device or "cpu", dtype=dtype), source=path)

    def predict(self, rgb: np.ndarray) -> np.ndarray:
        import cv2

        arr = np.asarray(rgb)
        if arr.ndim == 3:
            arr = arr[None]
        if arr.ndim != 4 or arr.shape[-1] != 3 or arr.dtype != np.uint8:
            raise DataError(f"the range network takes uint8 RGB panoramas (B, H, W, 3), got {arr.dtype} {arr.shape}",
                            where="policy.geometry.range_from_rgb", fix="pass the uncropped current RGB ERP")
        w, h = self.input_size
        imgs = np.stack([a if a.shape[:2] == (h, w) else cv2.resize(a, (w, h), interpolation=cv2.INTER_AREA)
                         for a in arr])
        return predict_depth(self.model, imgs, batch_size=len(imgs))


def check_range_config(geom_cfg: Any) -> None:
    """``range_from_rgb`` belongs to the ``depth`` encoder only."""
    if getattr(geom_cfg, "range_from_rgb", None) and geom_cfg.encoder != "depth":
        raise ConfigError(f"policy.geometry.range_from_rgb feeds the depth encoder, but the encoder is "
                          f"'{geom_cfg.encoder}'", where="policy.geometry.range_from_rgb",
                          fix="set policy.geometry.encoder=depth, or unset range_from_rgb")

"""Frozen geometry encoders: an RGB ERP → a feature grid over the full sphere (paper §3.4, Appendix A).

``build_geometry_encoder(cfg.policy.geometry)`` returns a :class:`GeometryEncoder` (or ``None``
for ``encoder: none``). ``encoder.encode(erp)`` takes uint8 RGB panoramas ``(B, H, W, 3)`` (or
one ``(H, W, 3)``), resizes each to ``input_size`` (1036×518 by default — the full panorama, no
pole crop) the way the encoder's own inference code does, and returns ``(B, C, h, w)`` whose
cells tile the sphere in ERP order (row 0 at the top, column 0 at lon = −π), ready for
:func:`panovln_cli.policy.fusion.align_to_tokens`.

``depth`` (CPU scale) is the simulator's rendered panoramic range through a fixed patch featuriser
(:class:`DepthPatchEncoder`): the ground-truth upper bound of the depth-based encoders; it takes
``(B, H, W)`` float32 range instead of RGB, and the trainable part is the fusion MLP ``f_ψ``.

Encoders (the ablation of Table "spatial encoder"): ``panovggt`` (default; 2048-d, 37×74 — our
implementation in :mod:`panovln_cli.policy.panovggt`, loading the official weights), and slots
that import their upstream packages lazily: ``unik3d`` (``unik3d.models.UniK3D``, DINOv2 ViT-L/14
``pixel_encoder``), ``da2`` (``da2.model.spherevit.SphereViT``, its ``dino`` ViT-L/14, fed at the size DA²'s own
inference uses: 580k–620k pixels, 1092×546 for a panorama) and
``dap`` (the Insta360 DAP checkout: ``networks.models.make`` → ``core.pretrained``, a DINOv3
ViT-L/16). Their last ViT layer is 1024-d.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import sys

import numpy as np
import torch
from torch import nn

from ..errors import ConfigError, DataError, MissingDependencyError
from .geometry_inputs import DA2_MAX_PIXELS, DA2_MIN_PIXELS, geometry_input_size
from .panovggt import IMAGENET_MEAN, IMAGENET_STD, PANOVGGT_HUB_ID, Aggregator, PanoVGGTConfig, load_panovggt

log = logging.getLogger(__name__)

VIT_L_DIM = 1024
UNIK3D_HUB_ID = "lpiccinelli/unik3d-vitl"
DA2_HUB_ID = "haodongli/DA-2"
# DA-2 configs/infer.json, "spherevit" section (SphereViT.from_pretrained takes the config dict)
DA2_CONFIG = {
    "inference": {"min_pixels": DA2_MIN_PIXELS, "max_pixels": DA2_MAX_PIXELS},
    "spherevit": {
        "vit_w_esphere": {"input_dims": [1024, 1024, 1024, 1024], "hidden_dim": 512, "num_heads": 8,
                          "expansion": 4, "num_layers_head": [2, 2, 2], "dropout": 0.0,
                          "layer_scale": 0.0001, "out_dim": 64, "kernel_size": 3,
                          "num_prompt_blocks": 1, "use_norm": False},
        "sphere": {"width": 1092, "height": 546, "hfov": 6.2832, "vfov": 3.1416},
    },
}


class GeometryEncoder(nn.Module):
    """Base class: frozen, eval-only; subclasses implement :meth:`forward_features` on [0, 1] images."""

    name = "geometry"
    patch_size = 14

    def __init__(self, input_size: tuple[int, int], feature_dim: int, patch_size: int | None = None):
        super().__init__()
        if patch_size is not None:
            self.patch_size = int(patch_size)
        w, h = int(input_size[0]), int(input_size[1])
        if w <= 0 or h <= 0 or w % self.patch_size or h % self.patch_size:
            raise ConfigError(f"geometry input size {w}x{h} is not a multiple of the {self.name} patch "
                              f"size {self.patch_size}", where="policy.geometry.input_size",
                              fix="use e.g. [1036, 518] (PanoVGGT, UniK3D, DA2) or [1024, 512] (DAP)")
        self.input_size = (w, h)
        self.feature_dim = int(feature_dim)
        self.load_report = None

    @property
    def grid_size(self) -> tuple[int, int]:
        """(h, w) of the output feature grid."""
        return self.input_size[1] // self.patch_size, self.input_size[0] // self.patch_size

    def freeze(self) -> GeometryEncoder:
        self.requires_grad_(False)
        return self.eval()

    def train(self, mode: bool = True):  # the encoder is frozen: always eval mode (paper §3.4)
        return super().train(False)

    def _param(self) -> torch.Tensor:
        p = next(self.parameters(), None)
        return p if p is not None else torch.zeros(())

    def preprocess(self, erp) -> torch.Tensor:
        """uint8 RGB ``(B, H, W, 3)`` / ``(H, W, 3)`` → ``(B, 3, h, w)`` in [0, 1] at ``input_size``."""
        import cv2

        arr = erp.detach().cpu().numpy() if torch.is_tensor(erp) else np.asarray(erp)
        if arr.ndim == 3:
            arr = arr[None]
        if arr.ndim != 4 or arr.shape[-1] != 3 or arr.dtype != np.uint8:
            raise DataError(f"the geometry encoder takes uint8 RGB panoramas (B, H, W, 3), got "
                            f"{arr.dtype} {arr.shape}", where=f"{self.name} encoder input")
        if arr.shape[2] != 2 * arr.shape[1]:
            raise DataError(f"the geometry encoder sees the full panorama (W = 2H), got "
                            f"{arr.shape[2]}x{arr.shape[1]}", where=f"{self.name} encoder input",
                            fix="pass the uncropped current ERP")
        w, h = self.input_size
        imgs = [cv2.resize(a, (w, h), interpolation=cv2.INTER_AREA) if a.shape[:2] != (h, w) else a for a in arr]
        x = torch.from_numpy(np.stack(imgs)).permute(0, 3, 1, 2).float().div_(255.0)
        p = self._param()
        return x.to(device=p.device)

    def forward_features(self, images: torch.Tensor) -> torch.Tensor:  # pragma: no cover - abstract
        raise NotImplementedError

    @torch.no_grad()
    def encode(self, erp) -> torch.Tensor:
        """Panoramas → ``(B, feature_dim, h, w)`` over the full sphere (encoder dtype and device)."""
        grid = self.forward_features(self.preprocess(erp))
        expect = (self.feature_dim, *self.grid_size)
        if tuple(grid.shape[1:]) != expect:
            raise RuntimeError(f"{self.name} returned a {tuple(grid.shape)} grid, expected (B, *{expect})")
        return grid

    def forward(self, erp):
        return self.encode(erp)


def _normalise(x: torch.Tensor, dtype) -> torch.Tensor:
    mean = torch.tensor(IMAGENET_MEAN, device=x.device).view(1, 3, 1, 1)
    std = torch.tensor(IMAGENET_STD, device=x.device).view(1, 3, 1, 1)
    return ((x - mean) / std).to(dtype)


class PanoVGGTEncoder(GeometryEncoder):
    """PanoVGGT's last aggregator layer (concat of the last two blocks): 2048-d on a 37×74 grid."""

    name = "panovggt"

    def __init__(self, aggregator: Aggregator):
        h, w = aggregator.config.image_size
        super().__init__((w, h), aggregator.config.feature_dim, aggregator.config.patch_size)
        self.aggregator = aggregator
        self.freeze()

    def forward_features(self, images):
        # each panorama is its own sequence (S = 1): frame and global attention see the same tokens
        return self.aggregator.feature_grid(images.to(self._param().dtype))


class UniK3DEncoder(GeometryEncoder):
    """UniK3D ViT-L: last layer of ``pixel_encoder`` (DINOv2 ViT-L/14), ImageNet-normalised input."""

    name = "unik3d"

    def __init__(self, input_size, checkpoint: str | None = None):
        super().__init__(input_size, VIT_L_DIM)
        try:
            from unik3d.models import UniK3D
        except ImportError as e:
            raise MissingDependencyError("unik3d", install="pip install git+https://github.com/lpiccinelli-eth/UniK3D",
                                         purpose="the UniK3D geometry encoder") from e
        self.backbone = UniK3D.from_pretrained(checkpoint or UNIK3D_HUB_ID).pixel_encoder
        self.freeze()

    def forward_features(self, images):
        outs, _ = self.backbone(_normalise(images, self._param().dtype))
        return outs[-1].permute(0, 3, 1, 2)  # (B, h, w, C) -> (B, C, h, w)


class DA2Encoder(GeometryEncoder):
    """DA² (SphereViT): last block of its ``dino`` ViT-L/14, ImageNet-normalised input."""

    name = "da2"

    def __init__(self, input_size, checkpoint: str | None = None):
        super().__init__(input_size, VIT_L_DIM)
        try:
            from da2.model.spherevit import SphereViT
        except ImportError as e:
            raise MissingDependencyError(
                "da2", install='pip install "git+https://github.com/EnVision-Research/DA-2#subdirectory=src"',
                purpose="the DA2 geometry encoder") from e
        self.backbone = SphereViT.from_pretrained(checkpoint or DA2_HUB_ID, config=DA2_CONFIG).dino
        self.freeze()

    def forward_features(self, images):
        feats = self.backbone(_normalise(images, self._param().dtype))
        return feats[-1].permute(0, 3, 1, 2)


@contextlib.contextmanager
def _in_checkout(code_dir: str):
    """DAP is a source checkout (no package) whose DINOv3 loader uses paths relative to its root."""
    old_cwd, added = os.getcwd(), code_dir not in sys.path
    if added:
        sys.path.insert(0, code_dir)
    os.chdir(code_dir)
    try:
        yield
    finally:
        os.chdir(old_cwd)


class DAPEncoder(GeometryEncoder):
    """DAP (Depth Any Panoramas): last of ``core.pretrained``'s DPT layers (DINOv3 ViT-L/16), [0, 1] input."""

    name = "dap"
    patch_size = 16
    LAYERS = (4, 11, 17, 23)  # DepthAnythingV2.intermediate_layer_idx["vitl"]

    def __init__(self, input_size, checkpoint: str | None = None, code_dir: str | None = None):
        super().__init__(input_size, VIT_L_DIM)
        install = ("git clone https://github.com/Insta360-Research-Team/DAP, install its requirements and set "
                   "policy.geometry.code_dir to the checkout (weights: huggingface.co/Insta360-Research/DAP-weights)")
        if not code_dir or not os.path.isdir(code_dir):
            raise MissingDependencyError("DAP", install=install, purpose="the DAP geometry encoder")
        if not checkpoint or not os.path.isfile(checkpoint):
            raise DataError("the DAP encoder needs its model.pth", where=str(checkpoint),
                            fix="set policy.geometry.checkpoint to DAP-weights/model.pth")
        code_dir = os.path.abspath(code_dir)
        try:
            with _in_checkout(code_dir):
                import networks.dap  # noqa: F401  (registers 'dap')
                from networks.models import make

                model = make({"name": "dap", "args": {"midas_model_type": "vitl", "max_depth": 1.0}})
        except ImportError as e:
            raise MissingDependencyError("DAP", install=install, purpose="the DAP geometry encoder") from e
        state = torch.load(checkpoint, map_location="cpu", weights_only=True)
        state = {(k.removeprefix("module.")): v for k, v in state.items()}
        own = model.state_dict()
        missing = [k for k in own if k.startswith("core.pretrained.") and k not in state]
        if missing:
            raise DataError(f"DAP checkpoint lacks encoder tensors, e.g. {', '.join(missing[:4])}", where=checkpoint)
        model.load_state_dict({k: v for k, v in state.items() if k in own}, strict=False)
        self.backbone = model.core.pretrained
        self.freeze()

    def forward_features(self, images):
        outs = self.backbone.get_intermediate_layers(images.to(self._param().dtype), list(self.LAYERS),
                                                     return_class_token=True)
        return outs[-1][0]  # (B, C, h, w)


DEPTH_PATCH = 16  # pixels per depth patch (the tiny VLM's vision patch size)
DEPTH_SUBCELLS = 4  # each patch is summarised by 4x4 mean log-ranges
DEPTH_POSITION_CHANNELS = 4  # sin/cos of longitude and latitude (geometry.positional)
DEPTH_MAX_M = 20.0  # ranges beyond (and rays that hit nothing) are clamped here


class DepthPatchEncoder(GeometryEncoder):
    """Simulator range → per-patch features: the ``DEPTH_SUBCELLS²`` mean ``log1p(range)`` values of
    each ``DEPTH_PATCH²`` patch plus a constant channel (so the fusion's RMSNorm keeps the absolute
    range, not only the pattern). Parameter-free and frozen like the paper's encoders; the fusion
    MLP after the 2×2 grouping is the trainable patch embedding.

    ``positional=True`` appends ``DEPTH_POSITION_CHANNELS`` channels — sin/cos of each patch centre's
    longitude and latitude (``panovln_cli.erp`` conventions) — as the patch features of a learned
    geometry encoder carry where they are (PanoVGGT's tokens have positional embeddings). Without
    them the fusion MLP sees the same input for a wall ahead and a wall behind, and a language model
    that averages the current tokens can no longer tell where the free space is
    (``training/probe.py: depth_readout``).
    """

    name = "depth"
    patch_size = DEPTH_PATCH

    def __init__(self, input_size, positional: bool = False, estimator=None):
        self.positional = bool(positional)
        extra = DEPTH_POSITION_CHANNELS if self.positional else 0
        super().__init__(input_size, DEPTH_SUBCELLS * DEPTH_SUBCELLS + 1 + extra, DEPTH_PATCH)
        self.estimator = estimator  # a RangeEstimator (plain object: not in the state dict) or None

    @property
    def needs_depth(self) -> bool:
        """Whether the input is the simulator's range (``False``: RGB through :attr:`estimator`)."""
        return self.estimator is None

    def preprocess(self, depth) -> torch.Tensor:
        """float range ``(B, H, W)`` / ``(H, W)`` in metres → ``(B, 1, h, w)`` at ``input_size``; with an
        :attr:`estimator`, uint8 RGB panoramas ``(B, H, W, 3)`` whose range it predicts first."""
        if self.estimator is not None:
            depth = self.estimator.predict(depth.detach().cpu().numpy() if torch.is_tensor(depth) else depth)
        arr = depth.detach().cpu().numpy() if torch.is_tensor(depth) else np.asarray(depth)
        if arr.ndim == 2:
            arr = arr[None]
        if arr.ndim != 3 or not np.issubdtype(arr.dtype, np.floating):
            raise DataError(f"the depth encoder takes float range panoramas (B, H, W), got {arr.dtype} {arr.shape}",
                            where="depth encoder input", fix="pass the simulator's ERP depth (render depth=True)")
        imgs = [depth_input(a, self.input_size) for a in arr]
        return torch.from_numpy(np.stack(imgs))[:, None]

    def forward_features(self, images):
        x = torch.log1p(images.float())
        cell = DEPTH_PATCH // DEPTH_SUBCELLS
        x = torch.nn.functional.avg_pool2d(x, cell)  # (B, 1, h·s, w·s)
        b, _, hs, ws = x.shape
        s = DEPTH_SUBCELLS
        x = x.view(b, hs // s, s, ws // s, s).permute(0, 2, 4, 1, 3).reshape(b, s * s, hs // s, ws // s)
        feats = [x, torch.ones_like(x[:, :1])]
        if self.positional:
            feats.append(patch_positions(hs // s, ws // s, x.dtype, x.device)[None].expand(b, -1, -1, -1))
        return torch.cat(feats, dim=1)


def patch_positions(h: int, w: int, dtype=torch.float32, device=None) -> torch.Tensor:
    """``(4, h, w)``: sin/cos of the longitude and latitude of the centres of an ``h × w`` full-sphere grid
    (lon = ((u+0.5)/w − 0.5)·2π, lat = (0.5 − (v+0.5)/h)·π; DESIGN §3)."""
    lon = ((torch.arange(w, dtype=torch.float64) + 0.5) / w - 0.5) * 2.0 * math.pi
    lat = (0.5 - (torch.arange(h, dtype=torch.float64) + 0.5) / h) * math.pi
    grid = torch.stack([lon.sin()[None].expand(h, w), lon.cos()[None].expand(h, w),
                        lat.sin()[:, None].expand(h, w), lat.cos()[:, None].expand(h, w)])
    return grid.to(dtype=dtype, device=device)


def depth_input(depth: np.ndarray, size) -> np.ndarray:
    """One range panorama (H, W) → float32 (h, w) at ``size`` = (W, H), clamped to [0, DEPTH_MAX_M]."""
    import cv2

    d = np.nan_to_num(np.asarray(depth, dtype=np.float32), nan=DEPTH_MAX_M, posinf=DEPTH_MAX_M)
    d = np.clip(d, 0.0, DEPTH_MAX_M)
    w, h = int(size[0]), int(size[1])
    if d.shape != (h, w):
        d = cv2.resize(d, (w, h), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(d, dtype=np.float32)


def build_geometry_encoder(geom_cfg, device=None, dtype=None) -> GeometryEncoder | None:
    """The frozen encoder named by ``policy.geometry.encoder`` (``None`` for ``none``)."""
    from .range_estimator import RangeEstimator, check_range_config

    check_range_config(geom_cfg)
    name = geom_cfg.encoder
    if name == "none":
        return None
    w, h = geom_cfg.input_size
    if name == "depth":
        rgb = getattr(geom_cfg, "range_from_rgb", None)
        estimator = RangeEstimator.load(rgb, device=device, dtype=dtype) if rgb else None
        return DepthPatchEncoder((w, h), positional=getattr(geom_cfg, "positional", False),
                                 estimator=estimator).freeze()
    if name == "panovggt":
        cfg = (PanoVGGTConfig.tiny() if geom_cfg.tiny else PanoVGGTConfig()).with_image_size(h, w)
        if w % cfg.patch_size or h % cfg.patch_size:
            raise ConfigError(f"PanoVGGT input {w}x{h} is not a multiple of 14",
                              where="policy.geometry.input_size", fix="use [1036, 518] (the released model's size)")
        source = geom_cfg.checkpoint or (PANOVGGT_HUB_ID if geom_cfg.pretrained and not geom_cfg.tiny else None)
        if source:
            agg, report = load_panovggt(source, cfg, device=device, dtype=dtype, allow_pickle=geom_cfg.allow_pickle)
            log.info(report.summary())
        else:
            with torch.device(device or "cpu"):
                agg = Aggregator(cfg)
            agg, report = agg.to(dtype=dtype), None
        enc = PanoVGGTEncoder(agg)
        enc.load_report = report
        return enc
    if geom_cfg.tiny:
        raise ConfigError(f"the {name} encoder has no tiny variant", where="policy.geometry.tiny",
                          fix="use encoder: panovggt (tiny) or none for CPU tests")
    if name == "unik3d":
        enc = UniK3DEncoder((w, h), geom_cfg.checkpoint)
    elif name == "da2":  # within DA²'s own inference pixel range (1036x518 -> 1092x546)
        enc = DA2Encoder(geometry_input_size(geom_cfg), geom_cfg.checkpoint)
    elif name == "dap":
        enc = DAPEncoder(geometry_input_size(geom_cfg), geom_cfg.checkpoint, geom_cfg.code_dir)
    else:
        raise ConfigError(f"unknown geometry encoder '{name}'", where="policy.geometry.encoder",
                          fix="one of panovggt, unik3d, da2, dap, depth, none")
    return enc.to(device=device, dtype=dtype).freeze()

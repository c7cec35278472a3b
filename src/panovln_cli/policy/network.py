"""The PanoVLN network: VLM backbone + frozen geometry encoder + trainable fusion MLP (Eq. 4).

``V̄_t = V_t + α f_ψ(G_t)`` is applied to the merged tokens of the **current** image only, after
the visual merger; history tokens pass through untouched; counts and order are preserved. The
fused features reach the language model through ``mm_encoder_outputs`` so training forward,
inference prefill and ``generate`` all take the same path.

``forward(batch)`` is the teacher-forcing step for training (batch from
:func:`.inputs.collate_training`): it returns the HF output with ``loss`` (mean token NLL over the
action-word labels, Eq. 1) and ``logits``.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import torch
from torch import nn

from .backbone import Backbone, ImageFeatures

log = logging.getLogger(__name__)


class PanoVLNModel(nn.Module):
    def __init__(self, backbone: Backbone, geometry: nn.Module | None = None, fusion: nn.Module | None = None,
                 progress_head: nn.Module | None = None, goal_room_head: nn.Module | None = None):
        super().__init__()
        self.backbone = backbone
        self.vlm = backbone.model  # registered: parameters, .to(), state_dict
        self.geometry = geometry
        self.fusion = fusion
        self.progress_head = progress_head  # training-only auxiliary (policy.progress_head)
        self.goal_room_head = goal_room_head  # training-only auxiliary (policy.goal_room_head)
        if geometry is not None:
            geometry.requires_grad_(False)
            geometry.eval()

    def train(self, mode: bool = True):
        super().train(mode)
        if self.geometry is not None:
            self.geometry.eval()  # frozen encoder (paper §3.4)
        return self

    @property
    def device(self):
        return self.backbone.device

    # ------------------------------------------------------------------ vision
    def encode_batch(self, pixel_values, image_grid_thw) -> list[ImageFeatures]:
        """All images in one vision-tower call (training)."""
        return self.backbone.encode_images(pixel_values, image_grid_thw)

    # most patches one inference vision-tower call takes (more are split over several calls)
    max_patches_per_call = 65536

    def encode_each(self, images: Sequence[Any]) -> list[ImageFeatures]:
        """Per-image features of ``images`` (inference), from as few vision-tower calls as
        :attr:`max_patches_per_call` allows: the patches concatenated with their ``grid_thw`` (the
        tower attends within each image, ``cu_seqlens``), the features split back per image and
        copied out of the shared output, so a cached frame keeps only its own tokens alive.
        A frame's features do not depend on which images share the call (row-wise ops and
        per-image attention; on CPU bit for bit, which tests/policy/test_history_cache.py checks)."""
        images = list(images)
        out: list[ImageFeatures] = []
        start = 0
        while start < len(images):
            end, n = start, 0
            while end < len(images) and (end == start or n + _patches(images[end]) <= self.max_patches_per_call):
                n += _patches(images[end])
                end += 1
            chunk = images[start:end]
            grid = torch.tensor([img.grid_thw for img in chunk], dtype=torch.long)
            pv = chunk[0].pixel_values if len(chunk) == 1 else torch.cat([img.pixel_values for img in chunk], dim=0)
            feats = self.backbone.encode_images(pv, grid)
            if len(chunk) > 1:
                feats = [f.with_merged(f.merged.clone()) if not f.deepstack else
                         ImageFeatures(f.merged.clone(), f.grid_thw, f.merge_size, tuple(d.clone() for d in f.deepstack))
                         for f in feats]
            out += feats
            start = end
        return out

    # ------------------------------------------------------------------ geometry
    @property
    def uses_geometry(self) -> bool:
        return self.geometry is not None and self.fusion is not None

    @torch.no_grad()
    def geometry_grids(self, panoramas) -> torch.Tensor:
        """Frozen encoder on full panoramas ``(B, H, W, 3)`` uint8 → ``(B, C, h, w)``."""
        return self.geometry.encode(panoramas)

    def fuse(self, feats: ImageFeatures, grid: torch.Tensor, rows: int, cols: int,
             lat_top: float, lat_bottom: float) -> ImageFeatures:
        """Eq. 4 on one (current) image's merged tokens; deepstack features are left as they are."""
        fused = self.fusion.fuse(feats.merged, grid.to(feats.merged.device), rows, cols, lat_top, lat_bottom)
        return feats.with_merged(fused)

    def fuse_current(self, feats: list[ImageFeatures], current_index: Sequence[int], grids: torch.Tensor | None,
                     layouts: Sequence[tuple]) -> list[ImageFeatures]:
        """Fuse the images at ``current_index`` (one per sample) with their geometry grids."""
        if not self.uses_geometry or grids is None:
            return feats
        out = list(feats)
        for b, i in enumerate(current_index):
            rows, cols, top, bottom = layouts[b]
            if top is None:  # perspective view: no ERP alignment
                continue
            if feats[i].rows != rows or feats[i].cols != cols:
                raise RuntimeError(f"current image {i} has a {feats[i].rows}x{feats[i].cols} token grid, "
                                   f"expected {rows}x{cols}")
            out[i] = self.fuse(feats[i], grids[b], rows, cols, top, bottom)
        return out

    # ------------------------------------------------------------------ training
    def forward(self, batch: dict[str, Any], logits_to_keep=None):
        """Teacher forcing. ``logits_to_keep`` (1-D column indices): logits only there and no HF loss
        (what the training loss uses); default: logits everywhere plus HF's ``loss``."""
        dev = self.device
        feats = self.encode_batch(batch["pixel_values"].to(dev), batch["image_grid_thw"])
        grids = None
        if self.uses_geometry and batch.get("geometry_input") is not None:
            grids = self.geometry_grids(batch["geometry_input"])
        feats = self.fuse_current(feats, batch["current_image_index"], grids, batch["current_layout"])
        progress = self.progress_head is not None and "progress" in batch
        goal_room = self.goal_room_head is not None and "goal_room" in batch
        aux = progress or goal_room
        out = self.vlm(
            input_ids=batch["input_ids"].to(dev),
            attention_mask=None if batch["attention_mask"] is None else batch["attention_mask"].to(dev),
            mm_token_type_ids=batch["mm_token_type_ids"].to(dev), image_grid_thw=batch["image_grid_thw"].to(dev),
            mm_encoder_outputs=self.backbone.encoder_outputs(feats),
            **({"labels": batch["labels"].to(dev)} if logits_to_keep is None
               else {"logits_to_keep": logits_to_keep.to(dev)}),
            **({"output_hidden_states": True} if aux else {}),
        )
        if aux:  # the hidden state that predicts the first action word, one per sample
            col = first_action_columns(batch["labels"], batch["action_positions"]).to(dev)
            h = out.hidden_states[-1][torch.arange(col.shape[0], device=dev), col]
            if progress:
                out.progress_pred = self.progress_head(h).squeeze(-1)
            if goal_room:
                out.goal_room_logit = self.goal_room_head(h).squeeze(-1)
            out.hidden_states = None
        return out


def first_action_columns(labels: torch.Tensor, positions: torch.Tensor) -> torch.Tensor:
    """(B,) the column whose next-token logits score each sample's first action word."""
    from .inputs import IGNORE_INDEX

    first = (labels[:, 1:] != IGNORE_INDEX) & (positions[:, 1:] == 0)
    if not bool(first.any(dim=1).all()):
        raise ValueError("a sample has no labelled first action")
    return first.int().argmax(dim=1)


def _patches(img: Any) -> int:
    t, h, w = img.grid_thw
    return int(t * h * w)


def build_fusion(geom_cfg: Any, feature_dim: int, hidden_size: int, device=None, dtype=None) -> nn.Module:
    from .fusion import GeometryFusion

    return GeometryFusion(feature_dim, hidden_size, fusion_hidden=geom_cfg.fusion_hidden, alpha=geom_cfg.alpha,
                          group=geom_cfg.group, zero_init=getattr(geom_cfg, "zero_init", False),
                          device=device, dtype=dtype)

"""Assembling the PanoVLN network (backbone, geometry encoder, fusion, progress head) from a policy
config and, for a checkpoint directory, its weight files; the files' names and (de)serialisation."""

from __future__ import annotations

import os
from typing import Any

from ..config.sections.policy import PolicyConfig
from ..errors import DataError

POLICY_FILE = "panovln_policy.json"
FUSION_FILE = "fusion.safetensors"
PROGRESS_FILE = "progress_head.safetensors"  # policy.progress_head (training-only auxiliary)
GOAL_ROOM_FILE = "goal_room_head.safetensors"  # policy.goal_room_head (training-only auxiliary)
GEOMETRY_FILE = "geometry.safetensors"


def _seeded(seed: int, fn):
    import torch

    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return fn()


def save_module(module: Any, path: str) -> None:
    """A module's state dict as one safetensors file (fusion, geometry encoder, progress head)."""
    from safetensors.torch import save_file

    save_file({k: v.detach().contiguous().cpu() for k, v in module.state_dict().items()}, path)


def load_module(module: Any, path: str, device: Any) -> None:
    """The inverse of :func:`save_module`, onto ``device``."""
    from safetensors.torch import load_file

    module.load_state_dict(load_file(path, device=str(device)))


def build_network(pcfg: PolicyConfig, source: str | None = None):
    """Backbone (+ geometry encoder and fusion unless ``geometry.encoder == none``)."""
    from .backbone import load_backbone
    from .network import PanoVLNModel, build_fusion
    from .range_estimator import check_range_config

    check_range_config(pcfg.geometry)  # before any weights load; also for encoder none
    backbone = load_backbone(pcfg, source)
    geom_cfg = pcfg.geometry
    geometry = fusion = None
    if geom_cfg.encoder != "none":
        from .geometry import build_geometry_encoder

        gfile = os.path.join(source, GEOMETRY_FILE) if source else None
        have_weights = bool(gfile and os.path.isfile(gfile))
        if have_weights:
            geom_cfg = geom_cfg.model_copy(update={"pretrained": False})
        geometry = _seeded(pcfg.seed + 1, lambda: build_geometry_encoder(geom_cfg, device=backbone.device,
                                                                         dtype=backbone.dtype))
        if have_weights:
            load_module(geometry, gfile, backbone.device)
        fusion = _seeded(pcfg.seed + 2, lambda: build_fusion(geom_cfg, geometry.feature_dim, backbone.hidden_size,
                                                             device=backbone.device, dtype=backbone.dtype))
        ffile = os.path.join(source, FUSION_FILE) if source else None
        if ffile and os.path.isfile(ffile):
            load_module(fusion, ffile, backbone.device)
        elif source and os.path.isfile(os.path.join(source, POLICY_FILE)):
            raise DataError(f"checkpoint '{source}' has geometry fusion on but no {FUSION_FILE}", where=source)
    progress = _aux_head(pcfg.progress_head, pcfg.seed + 3, backbone, source, PROGRESS_FILE)
    goal_room = _aux_head(pcfg.goal_room_head, pcfg.seed + 4, backbone, source, GOAL_ROOM_FILE)
    net = PanoVLNModel(backbone, geometry, fusion, progress, goal_room)
    net.eval()
    return net


def _aux_head(on: bool, seed: int, backbone: Any, source: str | None, filename: str) -> Any:
    """A training-only linear head on the hidden state (progress, goal room), its weights from
    ``source/filename`` when the checkpoint has them; None when ``on`` is false."""
    if not on:
        return None
    from torch import nn

    head = _seeded(seed, lambda: nn.Linear(backbone.hidden_size, 1).to(device=backbone.device, dtype=backbone.dtype))
    path = os.path.join(source, filename) if source else None
    if path and os.path.isfile(path):
        load_module(head, path, backbone.device)
    return head

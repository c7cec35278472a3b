"""Appendix A's optimiser: per-group learning rates, (fused) AdamW, cosine with 3 % warmup.

Parameter groups by name (Qwen2.5-VL / Qwen3-VL / Qwen3.5 module names):

* ``vision``    – ``visual.*`` except the merger(s): ``train.vision_lr`` (2e-6)
* ``merger``    – ``*merger*`` (the visual merger, Qwen3-VL's deepstack mergers): ``train.merger_lr``
* ``projector`` – the geometry fusion projector ``*fusion*`` / ``*projector*``: ``train.projector_lr``
* ``language``  – everything else (language model, lm_head, the auxiliary progress head): ``train.language_lr`` (2e-5)
* frozen        – the geometry encoder ``geometry.*`` / ``*geometry_encoder*`` (never trained)

Weight decay (0.01) applies to matrices; biases and norm weights (1-D tensors) get none, as
HF's Trainer does.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

GROUPS = ("vision", "merger", "projector", "language")
FROZEN_PATTERNS = ("geometry_encoder",)
FROZEN_PREFIXES = ("geometry.",)  # PanoVLNModel.geometry (policy/network.py)


def group_of(name: str) -> str | None:
    """The parameter group of a parameter name; ``None`` for frozen ones."""
    n = name.lower()
    if any(p in n for p in FROZEN_PATTERNS) or any(n.startswith(p) or f".{p}" in n for p in FROZEN_PREFIXES):
        return None
    if "merger" in n:
        return "merger"
    if "fusion" in n or "projector" in n:
        return "projector"
    if "visual." in n or n.startswith("visual") or ".vision_model." in n or "vision_tower" in n:
        return "vision"
    return "language"


def group_lrs(train_cfg: Any) -> dict[str, float]:
    return {"vision": train_cfg.vision_lr, "merger": train_cfg.merger_lr,
            "projector": train_cfg.projector_lr, "language": train_cfg.language_lr}


def freeze_frozen(model: Any) -> int:
    """Set ``requires_grad=False`` on the geometry encoder; returns the number of tensors frozen."""
    n = 0
    for name, p in model.named_parameters():
        if group_of(name) is None and p.requires_grad:
            p.requires_grad_(False)
            n += 1
    return n


def param_groups(named: Iterable[tuple[str, Any]], train_cfg: Any) -> list[dict[str, Any]]:
    """AdamW parameter groups (one per (group, decay) pair that has parameters)."""
    lrs = group_lrs(train_cfg)
    buckets: dict[tuple[str, bool], list] = {}
    names: dict[tuple[str, bool], list[str]] = {}
    for name, p in named:
        g = group_of(name)
        if g is None or not p.requires_grad:
            continue
        decay = p.dim() >= 2
        buckets.setdefault((g, decay), []).append(p)
        names.setdefault((g, decay), []).append(name)
    out = []
    for g in GROUPS:
        for decay in (True, False):
            if (g, decay) in buckets:
                out.append({"params": buckets[(g, decay)], "lr": lrs[g], "initial_lr": lrs[g],
                            "weight_decay": train_cfg.weight_decay if decay else 0.0, "group": g,
                            "names": names[(g, decay)]})
    return out


def make_optimizer(model: Any, train_cfg: Any, device: str) -> Any:
    import torch

    groups = param_groups(model.named_parameters(), train_cfg)
    if not groups:
        from ..errors import ConfigError

        raise ConfigError("the model has no trainable parameters", where="policy",
                          fix="check the policy config (is everything frozen?)")
    clean = [{k: v for k, v in g.items() if k != "names"} for g in groups]
    fused = bool(train_cfg.fused) and str(device).startswith("cuda")
    return torch.optim.AdamW(clean, betas=(0.9, 0.999), eps=1e-8, fused=fused or None)


def warmup_steps(total_steps: int, ratio: float) -> int:
    return int(math.ceil(ratio * total_steps))


def lr_factor(step: int, total_steps: int, warmup: int, schedule: str = "cosine") -> float:
    """Multiplier of the base LR at optimizer step ``step`` (0-based): linear warmup, then cosine to 0."""
    if warmup > 0 and step < warmup:
        return float(step + 1) / float(warmup + 1)
    if schedule == "constant":
        return 1.0
    span = max(1, total_steps - warmup)
    progress = min(1.0, float(step - warmup) / span)
    return 0.5 * (1.0 + math.cos(math.pi * progress))


def make_scheduler(optimizer: Any, total_steps: int, train_cfg: Any) -> Any:
    import torch

    w = warmup_steps(total_steps, train_cfg.warmup_ratio)
    return torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda s: lr_factor(s, total_steps, w, train_cfg.schedule))

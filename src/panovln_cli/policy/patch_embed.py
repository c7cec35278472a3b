"""The vision tower's patch embedding as one matrix product instead of a Conv3d.

Qwen2.5-VL, Qwen3-VL and Qwen3.5 embed each (temporal × patch × patch × channels) patch with an
``nn.Conv3d`` whose kernel equals its stride and the input: a convolution with one output position,
i.e. a dot product per patch. On CPU its backward pass (``convolution_backward``) is ~20% of a tiny
training step; ``F.linear`` with the same weight viewed as a matrix is the identical arithmetic
(same weights, same state dict, same outputs within float rounding) at a fraction of the cost.
The module is patched in place; ``save_pretrained`` and weight loading are unaffected.
"""

from __future__ import annotations

import types
from typing import Any


def _linear_forward(self, hidden_states):
    import torch.nn.functional as F

    w = self.proj.weight
    x = hidden_states.reshape(-1, w[0].numel()).to(dtype=w.dtype)
    return F.linear(x, w.reshape(w.shape[0], -1), self.proj.bias)


def is_patch_conv(module: Any) -> bool:
    """A ``*PatchEmbed`` module whose ``proj`` is a Conv3d with kernel == stride and no padding."""
    import torch.nn as nn

    proj = getattr(module, "proj", None)
    return (type(module).__name__.endswith("PatchEmbed") and isinstance(proj, nn.Conv3d)
            and tuple(proj.kernel_size) == tuple(proj.stride) and all(p == 0 for p in proj.padding)
            and proj.groups == 1 and tuple(proj.dilation) == (1, 1, 1))


def linearise_patch_embeds(model: Any) -> int:
    """Patch every such module of ``model``; returns how many were patched (idempotent)."""
    n = 0
    for m in model.modules():
        if is_patch_conv(m) and not getattr(m, "_panovln_linear", False):
            m.forward = types.MethodType(_linear_forward, m)
            m._panovln_linear = True
            n += 1
    return n

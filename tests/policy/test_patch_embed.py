"""The linear patch embedding is the Conv3d's arithmetic: same outputs and gradients, same state dict."""

from __future__ import annotations

import types

import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config.sections.policy import IMAGE_MAX_PIXELS, IMAGE_MIN_PIXELS
from panovln_cli.policy import backbone as bbm
from panovln_cli.policy.patch_embed import is_patch_conv, linearise_patch_embeds


def _patch_embeds(model):
    return [m for m in model.modules() if type(m).__name__.endswith("PatchEmbed")]


@pytest.mark.parametrize("kind", ["qwen3_5", "qwen3_vl", "qwen2_5_vl"])
def test_every_backbone_gets_the_linear_patch_embed_with_identical_outputs_and_grads(kind):
    bb = bbm.build_tiny_backbone(kind, min_pixels=IMAGE_MIN_PIXELS, max_pixels=IMAGE_MAX_PIXELS)
    embeds = _patch_embeds(bb.model)
    assert len(embeds) == 1 and embeds[0]._panovln_linear and is_patch_conv(embeds[0])
    pe = embeds[0]
    proj = pe.proj
    width = proj.weight[0].numel()
    x = torch.randn(37, width, dtype=torch.float64).float()
    conv_out = type(pe).forward(pe, x)  # the class's own Conv3d forward
    lin_out = pe(x)
    assert lin_out.shape == conv_out.shape == (37, proj.out_channels)
    torch.testing.assert_close(lin_out, conv_out, rtol=1e-5, atol=1e-5)

    g = torch.randn_like(conv_out)
    grads = []
    for fwd in (lambda: type(pe).forward(pe, x), lambda: pe(x)):
        proj.zero_grad(set_to_none=True)
        (fwd() * g).sum().backward()
        grads.append((proj.weight.grad.clone(), None if proj.bias is None else proj.bias.grad.clone()))
    torch.testing.assert_close(grads[0][0], grads[1][0], rtol=1e-4, atol=1e-5)
    if grads[0][1] is not None:
        torch.testing.assert_close(grads[0][1], grads[1][1], rtol=1e-4, atol=1e-5)
    assert "model.visual.patch_embed.proj.weight" in bb.model.state_dict()  # names unchanged


def test_linearise_is_idempotent_and_skips_other_convs():
    import torch.nn as nn

    class FakePatchEmbed(nn.Module):
        def __init__(self, stride):
            super().__init__()
            self.proj = nn.Conv3d(3, 8, kernel_size=(2, 4, 4), stride=stride)

    ok, overlapping = FakePatchEmbed((2, 4, 4)), FakePatchEmbed((1, 2, 2))
    holder = nn.ModuleList([ok, overlapping])
    assert linearise_patch_embeds(holder) == 1
    assert linearise_patch_embeds(holder) == 0
    assert isinstance(ok.forward, types.MethodType) and not getattr(overlapping, "_panovln_linear", False)

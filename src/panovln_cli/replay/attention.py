"""Paired panoramic attention cases (Appendix "Paired panoramic attention cases").

For one ERP and one instruction, each checkpoint's policy decodes its H actions greedily; the
prompt plus the decoded action tokens then go through the language model once more with eager
attention and ``output_attentions``. The heat map is the attention **from the predicted action
tokens (as queries) to the current image's merged tokens (as keys)**, averaged over the selected
full-attention layers (``replay.attention_layers``: ``all``, ``last`` or model layer indices),
all heads and all action tokens, then normalised over the image tokens. Merged tokens are in
Qwen's row-major merged-grid order over the pole-cropped ERP, so the grid is drawn over the
latitude band the encoder saw; the cropped caps are dimmed. Dashed lines bound the forward 90°
sector (longitude ±45° around the heading-centred column ``W/2``). The route clause (``--clause``,
else the instruction's first clause up to , ; . or "then") is drawn in red bold. No history
frames are used: both checkpoints see exactly the same single ERP and instruction. The figure and the
``replay --attention`` entry point are in :mod:`.attention_figure`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError, DataError


@dataclass
class AttentionMap:
    heat: np.ndarray  # (rows, cols) over the current image's merged tokens, sums to 1
    image_share: float  # attention mass on the current image before normalisation
    actions: list[str]
    rows: int
    cols: int
    lat_top: float
    lat_bottom: float
    layers: list[int]
    label: str


def _layer_selection(model: Any, spec: str) -> tuple[list[int], list[int]]:
    """(model layer ids, indices into ``outputs.attentions``) for ``spec``."""
    tcfg = getattr(model.config, "text_config", model.config)
    n = int(tcfg.num_hidden_layers)
    types = list(getattr(tcfg, "layer_types", None) or ["full_attention"] * n)
    full = [i for i, t in enumerate(types) if t == "full_attention"]
    if not full:
        raise DataError(
            "the model has no full-attention layer to read attention from", where="replay.attention_layers"
        )
    if spec == "all":
        chosen = full
    elif spec == "last":
        chosen = full[-1:]
    else:
        try:
            chosen = [int(s) % n for s in spec.split(",") if s.strip()]
        except ValueError:
            raise ConfigError(
                f"bad attention layer list '{spec}'",
                where="replay.attention_layers",
                fix="use 'all', 'last' or comma-separated layer indices",
            ) from None
        bad = [i for i in chosen if i not in full]
        if bad:
            raise ConfigError(
                f"layer(s) {bad} are not full-attention layers",
                where="replay.attention_layers",
                fix=f"full-attention layers of this model: {full}",
            )
    return chosen, [full.index(i) for i in chosen]


def _check_attention_policy(cfg: Any, net: Any, label: str) -> None:
    """An ERP policy whose VLM runs eager attention (the only one that returns the weights)."""
    if cfg.observation != "erp":
        raise DataError("the attention figure needs an ERP policy (policy.observation = erp)", where=label)
    impl = getattr(net.vlm.config, "_attn_implementation", None)
    if impl not in (None, "eager"):
        raise ConfigError(
            f"attention weights need eager attention, the model uses '{impl}'",
            where="policy.attn_implementation",
            fix="load the checkpoint with attn_implementation=eager",
        )


def _forward_with_attentions(policy: Any, call: Any) -> tuple[Any, list[int], list[int], Any]:
    """Greedy decode, then one forward pass over prompt + answer with the attention weights:
    (decode result, prompt ids, answer ids, model output)."""
    import torch

    from ..policy.decoding import greedy_decode

    net = policy.network
    with torch.inference_mode():
        feats = net.encode_each([p for p in call.images if p is not None])
        if net.uses_geometry and call.geometry_input is not None:
            grid = net.geometry_grids(call.geometry_input[None])[0]
            feats[-1] = net.fuse(
                feats[-1], grid, call.current_rows, call.current_cols, call.lat_top, call.lat_bottom
            )
        dev = net.device
        prefill = {
            "input_ids": call.input_ids.to(dev),
            "attention_mask": call.attention_mask.to(dev),
            "mm_token_type_ids": call.mm_token_type_ids.to(dev),
            "image_grid_thw": call.image_grid_thw.to(dev),
            "mm_encoder_outputs": net.backbone.encoder_outputs(feats),
        }
        res = greedy_decode(net.vlm, prefill, policy.vocab, policy.horizon)
        base = call.input_ids[0].tolist()
        answer: list[int] = []
        for i, w in enumerate(res.actions):
            answer += policy.vocab.word_ids(w, i)
        ids = torch.tensor([base + answer], dtype=torch.long, device=dev)
        mm = torch.zeros_like(ids, dtype=torch.int32)
        mm[0, : len(base)] = call.mm_token_type_ids[0]
        out = net.vlm(
            input_ids=ids,
            attention_mask=torch.ones_like(ids),
            mm_token_type_ids=mm,
            image_grid_thw=call.image_grid_thw.to(dev),
            mm_encoder_outputs=net.backbone.encoder_outputs(feats),
            output_attentions=True,
        )
    return res, base, answer, out


def _image_heat(out: Any, net: Any, layers: str, call: Any, base: list[int], answer: list[int],
                label: str) -> tuple[np.ndarray, float, list[int]]:
    """The answer tokens' attention over the current image's tokens, averaged over the picked layers
    and heads: (heat map normalised to sum 1, share of all attention, the model layers)."""
    import torch

    atts = [a for a in (out.attentions or ()) if a is not None]
    model_layers, picks = _layer_selection(net.vlm, layers)
    if not atts or max(picks) >= len(atts):
        raise DataError(
            "the model returned no attention weights",
            where=label,
            fix="load it with policy.attn_implementation=eager",
        )
    n_img = call.current_rows * call.current_cols
    img_pos = np.flatnonzero(call.mm_token_type_ids[0].numpy() == 1)[-n_img:]
    if len(img_pos) != n_img:
        raise DataError(f"found {len(img_pos)} current-image tokens, expected {n_img}", where=label)
    q_pos = np.arange(len(base), len(base) + len(answer))
    A = torch.stack([atts[i][0].float() for i in picks])  # (layers, heads, L, L)
    sub = A[:, :, q_pos][:, :, :, img_pos].mean(dim=(0, 1, 2)).cpu().numpy()  # (n_img,)
    share = float(sub.sum())
    heat = (sub / share if share > 0 else np.full(n_img, 1.0 / n_img)).reshape(
        call.current_rows, call.current_cols
    )
    return heat, share, model_layers


def policy_attention(
    policy: Any, erp_img: np.ndarray, instruction: str, *, layers: str = "all", label: str = ""
) -> AttentionMap:
    """Attention of one :class:`~panovln_cli.policy.model.PanoVLNPolicy` (eager attention)."""
    from ..policy.inputs import build_call_inputs

    cfg, net = policy.cfg, policy.network
    _check_attention_policy(cfg, net, label)
    call = build_call_inputs(
        net.backbone,
        cfg,
        instruction,
        erp_img,
        [],
        [],
        geometry_cfg=cfg.geometry if net.uses_geometry else None,
    )
    res, base, answer, out = _forward_with_attentions(policy, call)
    heat, share, model_layers = _image_heat(out, net, layers, call, base, answer, label)
    return AttentionMap(
        heat,
        share,
        list(res.actions),
        call.current_rows,
        call.current_cols,
        float(call.lat_top),
        float(call.lat_bottom),
        model_layers,
        label,
    )

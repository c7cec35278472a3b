"""The language-model-only decoding step gives the full forward's logits, and its mask is transformers' own."""

from __future__ import annotations

import pytest

torch = pytest.importorskip("torch")

from test_decoding import _prompts  # noqa: E402  (tests/policy is on sys.path)

from panovln_cli.policy.backbone import build_tiny_backbone  # noqa: E402
from panovln_cli.policy.decode_step import TextDecodeStep, fast_step_supported  # noqa: E402
from panovln_cli.policy.decoding import cache_kwarg, collate_prefills, output_cache  # noqa: E402

pytestmark = pytest.mark.usefixtures("one_torch_thread")

KINDS = ["qwen3_5", "qwen3_vl", "qwen2_5_vl"]


def _prefilled(bb, n_hist):
    """A left-padded batch prefilled with the full model: (cache, 2-D mask or None, next positions (3, B, 1))."""
    from panovln_cli.policy.decoding import _rope_deltas

    prefills = _prompts(bb, n_hist)
    batch, lengths = collate_prefills(prefills, bb.tokenizer.pad_token_id)
    with torch.inference_mode():
        out = bb.model(**batch, use_cache=True, logits_to_keep=1)
    deltas = _rope_deltas(bb.model, batch, lengths)
    pos = (lengths.view(-1, 1) + deltas.view(-1, 1)).view(1, -1, 1).expand(3, -1, 1)
    padded = bool((lengths != lengths.max()).any())
    return output_cache(out), (batch["attention_mask"] if padded else None), pos


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n_hist", [[0, 2, 1], [1]], ids=["padded", "one-prompt"])
def test_the_fast_step_gives_the_full_forwards_logits_and_cache(kind, n_hist):
    import copy

    bb = build_tiny_backbone(kind, seed=3)
    model = bb.model
    assert fast_step_supported(model)
    cache, mask, pos = _prefilled(bb, n_hist)
    if len(n_hist) == 1:
        assert mask is None  # nothing padded: no mask, as the decoder passes none
    b = pos.shape[1]
    kw = cache_kwarg(model)
    full_cache, fast_cache = cache, copy.deepcopy(cache)
    step = TextDecodeStep(model, mask, 4)
    full_mask = mask
    gen = torch.Generator().manual_seed(0)
    with torch.inference_mode():
        for i in range(4):  # four decoding steps: the mask grows and the caches stay in step
            ids = torch.randint(5, 200, (b, 1), generator=gen)
            step_kw = {kw: full_cache, "position_ids": pos + i}
            if full_mask is not None:
                full_mask = torch.cat([full_mask, full_mask.new_ones((b, 1))], dim=1)
                step_kw["attention_mask"] = full_mask
            out = model(input_ids=ids, use_cache=True, logits_to_keep=1, **step_kw)
            full_cache = output_cache(out)
            logits, fast_cache = step(ids, fast_cache, pos + i)
            assert torch.equal(logits, out.logits[:, -1]), f"step {i}: logits differ"
    assert fast_cache.get_seq_length() == full_cache.get_seq_length()


@pytest.mark.parametrize("kind", KINDS)
def test_the_ready_made_mask_is_the_one_transformers_builds(kind):
    """``create_causal_mask`` for a one-token query after a padded cache: the 4-D boolean padding mask."""
    from transformers.masking_utils import create_causal_mask

    bb = build_tiny_backbone(kind, seed=3)
    cache, mask, _ = _prefilled(bb, [0, 2, 1])
    b = mask.shape[0]
    grown = torch.cat([mask, mask.new_ones((b, 1))], dim=1)
    tcfg = getattr(bb.model.config, "text_config", bb.model.config)
    emb = torch.zeros((b, 1, tcfg.hidden_size))
    built = create_causal_mask(config=tcfg, inputs_embeds=emb, attention_mask=grown, cache=cache,
                               position_ids=None)
    ours = TextDecodeStep(bb.model, mask, 1).next_mask()
    assert built.dtype == torch.bool and ours.dtype == torch.bool
    assert torch.equal(built.expand(b, 1, 1, grown.shape[1]), ours)


def test_unsupported_attention_takes_the_full_forward():
    bb = build_tiny_backbone("qwen3_5", seed=3)
    tcfg = bb.model.config.text_config
    old = tcfg._attn_implementation
    try:
        tcfg._attn_implementation = "eager"  # eager wants an additive float mask: not ours
        assert not fast_step_supported(bb.model)
    finally:
        tcfg._attn_implementation = old
    assert fast_step_supported(bb.model)
    assert not fast_step_supported(torch.nn.Linear(2, 2))  # no language model at all

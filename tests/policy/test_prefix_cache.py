"""Prompt-prefix KV caching: the same plans as full prefills, computed once per episode and prefix."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config.sections.policy import PREDICTION_HORIZON, PolicyConfig, TinySizes
from panovln_cli.policy.backbone import build_tiny_backbone
from panovln_cli.policy.decoding import ActionVocabulary, greedy_decode, greedy_decode_batch, rope_positions
from panovln_cli.policy.inputs import build_call_inputs
from panovln_cli.policy.prefix_cache import (
    MIN_PREFIX_TOKENS,
    PrefixKVCache,
    supports_prefix_cache,
    text_prefix_length,
)

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _backbone(kind: str):
    sizes = TinySizes(linear_attention=False) if kind == "qwen3_5" else None
    return build_tiny_backbone(kind, seed=3, sizes=sizes)


def _prefill(bb, instruction: str, n_hist: int, seed: int):
    cfg = PolicyConfig(current_erp_size=(256, 128), history_erp_size=(128, 64))
    rng = np.random.default_rng(seed)
    erps = [rng.integers(0, 255, (128, 256, 3), dtype=np.uint8) for _ in range(n_hist + 1)]
    call = build_call_inputs(bb, cfg, instruction, erps[-1], erps[:-1], list(range(n_hist)))
    feats = bb.encode_images(torch.cat([p.pixel_values for p in call.images]), call.image_grid_thw)
    p = {"input_ids": call.input_ids, "attention_mask": call.attention_mask,
         "mm_token_type_ids": call.mm_token_type_ids, "image_grid_thw": call.image_grid_thw,
         "mm_encoder_outputs": bb.encoder_outputs(feats)}
    p["position_ids"] = rope_positions(bb.model, call.input_ids, call.mm_token_type_ids, call.image_grid_thw,
                                       call.attention_mask)
    return p


def test_only_models_whose_layers_are_all_full_attention_use_it():
    assert not supports_prefix_cache(build_tiny_backbone("qwen3_5", seed=3).model)  # Gated DeltaNet layers
    assert supports_prefix_cache(_backbone("qwen3_5").model)
    assert supports_prefix_cache(_backbone("qwen3_vl").model)


def test_the_prefix_is_the_text_before_the_first_image():
    bb = _backbone("qwen3_vl")
    p = _prefill(bb, "go to the kitchen", 1, 0)
    n = text_prefix_length(p)
    mm = p["mm_token_type_ids"][0]
    assert n >= MIN_PREFIX_TOKENS and int(mm[:n].abs().sum()) == 0 and int(mm[n]) != 0
    text = bb.tokenizer.decode(p["input_ids"][0, :n])
    assert text.rstrip().endswith("<|vision_start|>") and "go to the kitchen" in text


@pytest.mark.parametrize("kind", ["qwen3_5", "qwen3_vl", "qwen2_5_vl"])
def test_batched_decode_on_cached_prefixes_equals_each_full_prompt_alone(kind):
    """Prefixes of different lengths (instructions) and suffixes of different lengths (0..2 history
    frames) in one batch: pads on both sides of each prefix; every sample decodes as it would alone."""
    bb = _backbone(kind)
    v = ActionVocabulary.from_tokenizer(bb.tokenizer)
    prefills = [_prefill(bb, "go" + " and turn left" * k, n, seed=k) for k, n in enumerate([0, 2, 1])]
    cache = PrefixKVCache()
    prefixes = [cache.lookup(bb.model, f"ep{k}", p) for k, p in enumerate(prefills)]
    assert len({p.length for p in prefixes}) == 3
    alone = [greedy_decode(bb.model, p, v, PREDICTION_HORIZON) for p in prefills]
    batch = greedy_decode_batch(bb.model, prefills, v, PREDICTION_HORIZON, pad_token_id=bb.tokenizer.pad_token_id,
                                prefixes=prefixes)
    one = greedy_decode_batch(bb.model, prefills[1:2], v, PREDICTION_HORIZON, prefixes=prefixes[1:2])[0]
    for a, b in zip(alone, batch):
        assert a.actions == b.actions
        np.testing.assert_allclose(b.scores, a.scores, atol=1e-4)
        np.testing.assert_allclose(b.uncertainty, a.uncertainty, atol=1e-4)
    assert one.actions == alone[1].actions
    np.testing.assert_allclose(one.scores, alone[1].scores, atol=1e-4)


def test_prefixes_are_computed_once_per_episode_and_forgotten_on_reset():
    bb = _backbone("qwen3_vl")
    cache = PrefixKVCache()
    first, later, later2 = (_prefill(bb, "go to the kitchen", n, seed=n) for n in (0, 1, 2))
    a = cache.lookup(bb.model, "e", first)
    b = cache.lookup(bb.model, "e", later)  # "History memory …" follows the instruction: another prefix
    c = cache.lookup(bb.model, "e", later2)
    assert a is not b and b is c
    assert (cache.stats.misses, cache.stats.hits) == (2, 1)
    assert cache.lookup(bb.model, "other", later2) is not c  # per episode: weights may change in between
    cache.reset("e")
    assert cache.lookup(bb.model, "e", later2) is not c and cache.stats.misses == 4


def test_a_prompt_without_explicit_text_positions_gets_no_prefix():
    bb = _backbone("qwen3_vl")
    p = _prefill(bb, "go to the kitchen", 1, 0)
    assert PrefixKVCache().lookup(bb.model, "e", {k: v for k, v in p.items() if k != "position_ids"}) is None
    shifted = dict(p, position_ids=p["position_ids"] + 1)
    assert PrefixKVCache().lookup(bb.model, "e", shifted) is None


def test_policy_plans_with_and_without_the_prefix_cache_are_the_same():
    from panovln_cli.config import load_config
    from panovln_cli.policy.base import ListHistory, PolicyInput, make_policy

    frames = [np.random.default_rng(i).integers(0, 255, (120, 240, 3), dtype=np.uint8) for i in range(8)]
    plans = {}
    for on in (True, False):
        cfg = load_config("base/cpu", ["policy.tiny_size.linear_attention=false", f"policy.prefix_cache={on}"]).config
        pol = make_policy("panovln", cfg)
        assert (pol.prefixes is not None) == on
        pol.reset("a")
        pol.reset("b")
        seq = []
        for t in (0, 3, 7):  # growing history; two episodes with different instructions in one batch
            inputs = [PolicyInput("go to the kitchen", t, frames[t], ListHistory(frames[:t + 1]), episode_id="a"),
                      PolicyInput("turn left at the sofa and stop", t, frames[t], ListHistory(frames[:t + 1]),
                                  episode_id="b")]
            seq += pol.plan_batch(inputs) + [pol.plan(inputs[1])]
        plans[on] = seq
        if on:
            assert pol.prefixes.stats.misses == 4 and pol.prefixes.stats.hits == 5
    for a, b in zip(plans[True], plans[False]):
        assert a.actions == b.actions
        np.testing.assert_allclose(a.q, b.q, atol=1e-4)

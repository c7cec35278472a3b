"""Constrained greedy decoding: H words, q normalised over the four actions, whole-word scores."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.actions import ACTIONS, normalise_over_actions
from panovln_cli.config.sections.policy import PREDICTION_HORIZON, PolicyConfig
from panovln_cli.policy.backbone import build_tiny_backbone
from panovln_cli.policy.decoding import ActionVocabulary, greedy_decode, sequence_word_scores
from panovln_cli.policy.inputs import build_call_inputs

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _setup(kind: str):
    from panovln_cli.config.sections.policy import IMAGE_MIN_PIXELS

    bb = build_tiny_backbone(kind, seed=3, min_pixels=IMAGE_MIN_PIXELS)
    cfg = PolicyConfig(current_erp_size=(256, 128), history_erp_size=(128, 64))
    rng = np.random.default_rng(0)
    erp = rng.integers(0, 255, (128, 256, 3), dtype=np.uint8)
    call = build_call_inputs(bb, cfg, "walk forward then turn right", erp, [erp], [0])
    feats = bb.encode_images(torch.cat([p.pixel_values for p in call.images]), call.image_grid_thw)
    prefill = {"input_ids": call.input_ids, "attention_mask": call.attention_mask,
               "mm_token_type_ids": call.mm_token_type_ids, "image_grid_thw": call.image_grid_thw,
               "mm_encoder_outputs": bb.encoder_outputs(feats)}
    return bb, prefill


@pytest.fixture(scope="module")
def setup():
    return _setup("qwen3_5")


def test_vocabulary_word_tokens(setup):
    bb, _ = setup
    v = ActionVocabulary.from_tokenizer(bb.tokenizer)
    assert len(v.first) == len(v.later) == len(ACTIONS)
    assert v.single_token  # as in Qwen's vocabulary; multi-token words: test_multi_token_words_are_scored_whole
    text = "forward left right stop"
    ids = [t for i, w in enumerate(text.split()) for t in v.word_ids(w, i)]
    assert ids == bb.tokenizer(text, add_special_tokens=False)["input_ids"]


def test_greedy_decode_h18_and_normalised_q(setup):
    bb, prefill = setup
    v = ActionVocabulary.from_tokenizer(bb.tokenizer)
    res = greedy_decode(bb.model, prefill, v, PREDICTION_HORIZON)
    assert len(res.actions) == 18 and all(a in ACTIONS for a in res.actions)
    assert res.q.shape == (18, 4) and np.allclose(res.q.sum(1), 1.0)
    assert np.allclose(res.q, normalise_over_actions(res.scores))
    assert [ACTIONS[i] for i in res.scores.argmax(1)] == res.actions  # greedy over whole words
    u = res.uncertainty
    assert u.shape == (18,) and np.all(u >= 0)
    assert set(res.timing) >= {"prefill_s", "decode_s", "total_s"}
    # the KV-cached scores equal a cache-free full forward per (position, word)
    ref = sequence_word_scores(bb.model, prefill, v, res.actions[:2])
    assert np.allclose(res.scores[:2], ref, atol=1e-4)


def test_multi_token_words_are_scored_whole(setup):
    """Every word several tokens long (a tokenizer that splits them): scores are sums over tokens."""
    bb, prefill = setup
    tok = bb.tokenizer
    pieces = [tok.convert_tokens_to_ids(t) for t in ("st", "op", "Ġfor", "ward", "Ġle", "ft", "Ġri", "ght")]
    if any(p is None or p == tok.unk_token_id for p in pieces):
        pieces = list(range(300, 308))
    words = (tuple(pieces[0:2]), tuple(pieces[2:4]), (pieces[4], pieces[5], pieces[0]), tuple(pieces[6:8]))
    v = ActionVocabulary(words, words)
    res = greedy_decode(bb.model, prefill, v, 2)
    ref = sequence_word_scores(bb.model, prefill, v, res.actions)
    assert np.allclose(res.scores, ref, atol=1e-4)
    assert res.forwards > 2  # candidates beyond the first token needed their own forward passes


@pytest.mark.parametrize("kind", ["qwen3_vl", "qwen2_5_vl"])
def test_other_backbones_cached_scores_match_reference(kind):
    bb, prefill = _setup(kind)
    v = ActionVocabulary.from_tokenizer(bb.tokenizer)
    res = greedy_decode(bb.model, prefill, v, 2)
    assert np.allclose(res.scores, sequence_word_scores(bb.model, prefill, v, res.actions), atol=1e-4)


def test_one_policy_call_raises_no_deprecation_warning_on_the_installed_transformers():
    """Decoding passes the KV cache under the name the installed transformers expects (``cache`` on 5.27+)."""
    import warnings

    import numpy as np

    from panovln_cli.config import load_config
    from panovln_cli.policy.base import ListHistory, PolicyInput, make_policy
    from panovln_cli.policy.model import torch_threads

    with torch_threads(1):
        pol = make_policy("panovln", load_config("base/cpu").config)
        frames = [np.zeros((120, 240, 3), np.uint8)] * 3
        with warnings.catch_warnings():
            warnings.simplefilter("error", FutureWarning)
            warnings.simplefilter("error", DeprecationWarning)
            plan = pol.plan(PolicyInput("go to the kitchen", 2, frames[-1], ListHistory(frames), episode_id="w"))
    assert len(plan.actions) == 18


def _prompts(bb, n_hist_list, seed=1):
    """Prefills of different lengths (0..2 history frames, different instructions): padding needed."""
    cfg = PolicyConfig(current_erp_size=(256, 128), history_erp_size=(128, 64))
    rng = np.random.default_rng(seed)
    out = []
    for k, n in enumerate(n_hist_list):
        erps = [rng.integers(0, 255, (128, 256, 3), dtype=np.uint8) for _ in range(n + 1)]
        call = build_call_inputs(bb, cfg, "go" + " and turn left" * k, erps[-1], erps[:-1], list(range(n)))
        feats = bb.encode_images(torch.cat([p.pixel_values for p in call.images]), call.image_grid_thw)
        out.append({"input_ids": call.input_ids, "attention_mask": call.attention_mask,
                    "mm_token_type_ids": call.mm_token_type_ids, "image_grid_thw": call.image_grid_thw,
                    "mm_encoder_outputs": bb.encoder_outputs(feats)})
    return out


@pytest.mark.parametrize("kind", ["qwen3_5", "qwen3_vl", "qwen2_5_vl"])
def test_batched_decode_of_padded_prompts_equals_each_prompt_alone(kind):
    """Left padding + attention mask + M-RoPE positions that skip the pads (Qwen3.5 here also has
    linear-attention layers, which zero the pads): every sample decodes as it would alone."""
    from panovln_cli.policy.decoding import greedy_decode_batch

    bb = build_tiny_backbone(kind, seed=3)
    v = ActionVocabulary.from_tokenizer(bb.tokenizer)
    prefills = _prompts(bb, [0, 2, 1])
    assert len({p["input_ids"].shape[1] for p in prefills}) == 3
    alone = [greedy_decode(bb.model, p, v, PREDICTION_HORIZON) for p in prefills]
    batch = greedy_decode_batch(bb.model, prefills, v, PREDICTION_HORIZON, pad_token_id=bb.tokenizer.pad_token_id)
    for a, b in zip(alone, batch):
        assert a.actions == b.actions
        np.testing.assert_allclose(b.scores, a.scores, atol=1e-4)
        np.testing.assert_allclose(b.uncertainty, a.uncertainty, atol=1e-4)
        assert b.forwards == PREDICTION_HORIZON and b.timing["batch"] == 3


def test_batched_decode_with_multi_token_words_falls_back_to_one_sample_at_a_time(setup):
    from panovln_cli.policy.decoding import greedy_decode_batch

    bb, prefill = setup
    words = tuple((300 + 2 * i, 301 + 2 * i) for i in range(4))
    v = ActionVocabulary(words, words)
    prefills = [prefill, _prompts(bb, [1])[0]]
    batch = greedy_decode_batch(bb.model, prefills, v, 3)
    for p, b in zip(prefills, batch):
        ref = sequence_word_scores(bb.model, p, v, b.actions)
        assert np.allclose(b.scores, ref, atol=1e-4)


def test_gate_stop_replaces_only_stops_below_the_confidence():
    from panovln_cli.policy.decoding import gate_stop

    # rows: confident stop (q ~ 0.88), weak stop (q ~ 0.3 > each other word's), a forward
    scores = torch.log(torch.tensor([[0.88, 0.04, 0.04, 0.04], [0.30, 0.20, 0.25, 0.25], [0.1, 0.7, 0.1, 0.1]]))
    choice = scores.argmax(dim=1)
    assert gate_stop(scores, choice, 0.0).tolist() == [0, 0, 1]
    assert gate_stop(scores, choice, 0.5).tolist() == [0, 2, 1]  # the best other word; ties: the first
    assert gate_stop(scores, choice, 0.9).tolist() == [1, 2, 1]


class _StopBiased(torch.nn.Module):
    """The tiny model with ``bias`` added to the stop word's logits (a random model rarely stops)."""

    def __init__(self, m, ids, bias):
        super().__init__()
        self.m, self.ids, self.bias = m, ids, bias
        self.model, self.config = m.model, m.config

    def forward(self, input_ids=None, cache=None, **kw):
        out = self.m(input_ids=input_ids, cache=cache, **kw)
        out.logits[..., self.ids] += self.bias
        return out


@pytest.mark.parametrize("batched", [True, False])
def test_a_stop_gate_of_one_never_stops_and_q_stays_eq2(setup, batched):
    from panovln_cli.policy.decoding import _greedy_decode_one, greedy_decode_batch

    bb, prefill = setup
    v = ActionVocabulary.from_tokenizer(bb.tokenizer)
    model = _StopBiased(bb.model, [v.first[0][0], v.later[0][0]], 4.0)  # the random model, made to stop
    plain = greedy_decode(model, prefill, v, PREDICTION_HORIZON)
    gated = (greedy_decode_batch(model, [prefill], v, PREDICTION_HORIZON, min_stop_q=0.999999)[0] if batched
             else _greedy_decode_one(model, prefill, v, PREDICTION_HORIZON, min_stop_q=0.999999))
    assert "stop" in plain.actions and "stop" not in gated.actions
    first_stop = next((i for i, a in enumerate(plain.actions) if a == "stop"), None)
    k = PREDICTION_HORIZON if first_stop is None else first_stop
    assert gated.actions[:k] == plain.actions[:k]  # identical up to the first gated stop
    np.testing.assert_allclose(gated.q, normalise_over_actions(gated.scores))
    assert np.allclose(gated.scores[: k + 1], plain.scores[: k + 1], atol=1e-5)

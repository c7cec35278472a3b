"""Input preparation: pole crop sizes, history sampling, paper token counts, training batches."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config.sections.policy import (
    CURRENT_ERP_SIZE,
    HISTORY_ERP_SIZE,
    HISTORY_MAX_FRAMES,
    HISTORY_WINDOW,
    POLE_CROP_DEG,
    PolicyConfig,
)
from panovln_cli.errors import DataError
from panovln_cli.policy import inputs as I
from panovln_cli.policy.backbone import build_tiny_backbone
from panovln_cli.policy.decoding import ActionVocabulary
from panovln_cli.policy.image_processing import token_grid

pytestmark = pytest.mark.usefixtures("one_torch_thread")


@pytest.fixture(scope="module")
def bb():
    from panovln_cli.config.sections.policy import IMAGE_MAX_PIXELS, IMAGE_MIN_PIXELS

    return build_tiny_backbone("qwen3_5", min_pixels=IMAGE_MIN_PIXELS, max_pixels=IMAGE_MAX_PIXELS)


def _erp(w, h, seed=0):
    return np.random.default_rng(seed).integers(0, 255, (h, w, 3), dtype=np.uint8)


def test_paper_defaults():
    assert (CURRENT_ERP_SIZE, HISTORY_ERP_SIZE, POLE_CROP_DEG) == ((960, 480), (448, 224), 20.0)
    assert (HISTORY_MAX_FRAMES, HISTORY_WINDOW) == (10, 100)


def test_resize_then_crop_sizes():
    cfg = PolicyConfig()
    src = _erp(1920, 960)
    assert I.prepare_image(src, cfg, current=True).shape == (374, 960, 3)
    assert I.prepare_image(src, cfg, current=False).shape == (174, 448, 3)
    top, bottom = I.lat_range(cfg)
    assert top == pytest.approx(-bottom) and top < np.pi / 2 - np.deg2rad(19.5)
    persp = PolicyConfig(observation="perspective")
    assert I.prepare_image(src, persp, current=True).shape == (480, 640, 3)  # 90° view from the ERP
    assert I.prepare_image(_erp(320, 240), persp, current=False).shape == (240, 320, 3)
    with pytest.raises(DataError):
        I.prepare_image(_erp(300, 200), cfg, current=True)
    with pytest.raises(DataError):
        I.prepare_image(np.zeros((10, 20), np.uint8), cfg, current=True)


def test_history_indices_rule():
    assert I.history_indices(0, 10, 100) == []
    assert I.history_indices(5, 10, 100) == [0, 1, 2, 3, 4]
    assert I.history_indices(100, 10, 100) == list(range(0, 100, 10))
    late = I.history_indices(205, 10, 100)
    assert late == list(range(110, 205, 10)) and all(105 <= i < 205 for i in late)
    for step in range(1, 400, 7):
        for mode in ("grid", "linspace"):
            idx = I.history_indices(step, 10, 100, mode)
            assert idx == I.history_indices(step, 10, 100, mode)  # deterministic
            assert 0 < len(idx) <= 10 and idx == sorted(set(idx))
            assert all(max(0, step - 100) <= i < step for i in idx)  # window, current excluded
    assert len(I.history_indices(60, 10, 100, "linspace")) == 10
    # grid sampling is stable across calls once the window is full: most frames carry over
    a, b = set(I.history_indices(300, 10, 100)), set(I.history_indices(306, 10, 100))
    assert len(a & b) >= 9


def test_grid_history_is_exactly_m_frames_spread_over_the_window():
    """Appendix A: up to 10 frames from the latest 100 -- exactly 10 once 10 past frames exist
    (the old grid gave 6-9 at steps 11-100), uniform over the latest min(100, n)."""
    from panovln_cli.config.sections.policy import HISTORY_MAX_FRAMES, HISTORY_WINDOW

    assert (HISTORY_MAX_FRAMES, HISTORY_WINDOW) == (10, 100)
    m, w = HISTORY_MAX_FRAMES, HISTORY_WINDOW
    for step in range(1, 600):
        idx = I.history_indices(step, m, w)
        lo = max(0, step - w)
        n = step - lo
        assert len(idx) == min(m, n) and idx == sorted(set(idx)), step
        if n <= m:
            continue
        s = n // m
        assert all(i % s == 0 for i in idx)  # on the absolute grid of stride s
        assert idx[0] - lo < s and step - 1 - idx[-1] < s  # spans the whole window
        assert set(np.diff(idx)) <= {s, 2 * s}  # evenly spread
    # other sizes keep the count too
    for m2, w2 in ((4, 30), (7, 64), (1, 10)):
        for step in range(1, 200):
            assert len(I.history_indices(step, m2, w2)) == min(m2, step, w2)


def test_paper_token_counts_360_and_70(bb):
    cfg = PolicyConfig(backbone="qwen3_5")
    frames = [_erp(1920, 960, s) for s in range(10)]
    call = I.build_call_inputs(bb, cfg, "walk forward", frames[0], frames, list(range(10)))
    assert call.image_tokens == [70] * 10 + [360]
    assert call.current_tokens == 360 and (call.current_rows, call.current_cols) == (12, 30)
    assert call.visual_tokens == 360 + 10 * 70 == 1060
    assert int((call.input_ids == bb.config.image_token_id).sum()) == 1060
    assert call.budget()["visual_tokens"] == 1060
    assert token_grid(bb.image_processor, 960, 374) == (12, 30)
    assert token_grid(bb.image_processor, 448, 174) == (5, 14)


def test_text_expansion_matches_the_processor(bb):
    from panovln_cli.policy.prompt import render_prompt

    cfg = PolicyConfig(backbone="qwen3_5", current_erp_size=(256, 128), history_erp_size=(128, 64))
    cur, hist = _erp(512, 256, 1), [_erp(512, 256, 2), _erp(512, 256, 3)]
    call = I.build_call_inputs(bb, cfg, "turn left", cur, hist, [0, 1])
    imgs = [I.prepare_image(h, cfg, False) for h in hist] + [I.prepare_image(cur, cfg, True)]
    ref = bb.processor(text=[render_prompt(bb.processor, "turn left", 2, 18)], images=imgs, return_tensors="pt")
    assert torch.equal(ref["input_ids"], call.input_ids)
    assert torch.equal(ref["mm_token_type_ids"].to(torch.int32), call.mm_token_type_ids)
    assert torch.equal(ref["image_grid_thw"], call.image_grid_thw)
    assert torch.equal(ref["pixel_values"], torch.cat([p.pixel_values for p in call.images]))


def test_training_example_labels_only_action_tokens(bb):
    cfg = PolicyConfig(backbone="qwen3_5", current_erp_size=(256, 128), history_erp_size=(128, 64))
    target = ["forward"] * 5 + ["left", "left", "right"] + ["stop"] * 10
    vocab = ActionVocabulary.from_tokenizer(bb.tokenizer)
    ex = I.build_training_example(bb, cfg, "go to the kitchen", _erp(512, 256), [_erp(512, 256, 5)], target, vocab)
    lab = ex["labels"]
    keep = lab != I.IGNORE_INDEX
    assert bb.tokenizer.decode(ex["input_ids"][keep]) == " ".join(target)
    n_word_tokens = sum(len(vocab.word_ids(w, i)) for i, w in enumerate(target))
    assert int(keep.sum()) == n_word_tokens
    assert bb.tokenizer.decode(ex["input_ids"][-1:]) == "<|im_end|>" and lab[-1] == I.IGNORE_INDEX
    ex2 = I.build_training_example(bb, cfg, "stop", _erp(512, 256, 7), [], ["stop"] * 18, vocab)
    batch = I.collate_training([ex, ex2], bb.tokenizer.pad_token_id)
    assert batch["input_ids"].shape[0] == 2 and batch["current_image_index"] == [1, 2]
    assert batch["image_grid_thw"].shape[0] == 3
    assert int((batch["labels"] != I.IGNORE_INDEX).sum()) == n_word_tokens + 18
    with pytest.raises(DataError):
        I.build_training_example(bb, cfg, "x", _erp(512, 256), [], ["stop"] * 3, vocab)


def test_input_side_pickles_and_builds_the_same_example(bb):
    import pickle

    cfg = PolicyConfig(backbone="qwen3_5", current_erp_size=(256, 128), history_erp_size=(128, 64))
    side = pickle.loads(pickle.dumps(bb.input_side()))
    args = ("go", _erp(512, 256, 1), [_erp(512, 256, 2)], ["left"] * 18)
    a, b = I.build_training_example(bb, cfg, *args), I.build_training_example(side, cfg, *args)
    assert torch.equal(a["input_ids"], b["input_ids"]) and torch.equal(a["labels"], b["labels"])
    assert torch.equal(a["pixel_values"], b["pixel_values"])
    from types import SimpleNamespace  # any view with processor/tokenizer/image_processor/config works

    view = SimpleNamespace(processor=bb.processor, tokenizer=bb.tokenizer, image_processor=bb.image_processor,
                           config=SimpleNamespace(image_token_id=bb.config.image_token_id))
    assert torch.equal(I.build_training_example(view, cfg, *args)["input_ids"], a["input_ids"])


@pytest.mark.parametrize("kind", ["qwen3_5", "qwen2_5_vl"])
def test_fast_image_preprocessing_gives_the_processors_pixel_values_bit_for_bit(kind):
    torch = pytest.importorskip("torch")
    from panovln_cli.policy.backbone import spec_for
    from panovln_cli.policy.image_processing import _fast_ok, fast_process_image, hf_process_image
    from panovln_cli.policy.processors import make_image_processor

    ip = make_image_processor(spec_for(kind), min_pixels=1024)
    rng = np.random.default_rng(7)
    # a resize to multiples of 32 / 28 px (odd sizes), none needed (exact multiples), a tall strip
    for h, w in [(101, 256), (97, 203), (64, 128), (96, 256), (300, 17), (240, 480)]:
        img = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
        assert _fast_ok(ip, img)
        ref, got = hf_process_image(ip, img), fast_process_image(ip, img)
        assert got.grid_thw == ref.grid_thw and got.merge_size == ref.merge_size
        assert got.pixel_values.dtype == ref.pixel_values.dtype
        assert torch.equal(got.pixel_values, ref.pixel_values), (h, w)


def test_fast_image_preprocessing_leaves_unusual_processors_to_the_processor():
    from panovln_cli.policy.backbone import spec_for
    from panovln_cli.policy.image_processing import _fast_ok
    from panovln_cli.policy.processors import make_image_processor

    ip = make_image_processor(spec_for("qwen3_5"))
    assert not _fast_ok(ip, np.zeros((8, 16), np.uint8))  # grey: the processor converts it
    ip.do_normalize = False
    assert not _fast_ok(ip, np.zeros((8, 16, 3), np.uint8))


def test_memoised_prompt_tokens_equal_a_fresh_tokenisation():
    pytest.importorskip("torch")
    from panovln_cli.policy import inputs as pin
    from panovln_cli.policy.backbone import build_tiny_backbone
    from panovln_cli.policy.prompt import render_prompt

    bb = build_tiny_backbone("qwen3_5")
    counts = [8, 8, 24]
    pin._PROMPTS.clear()
    first = pin.prompt_tokens(bb, "walk to the door", 2, 18, False, counts)
    again = pin.prompt_tokens(bb, "walk to the door", 2, 18, False, counts)
    text = pin.expand_image_pads(render_prompt(bb.processor, "walk to the door", 2, 18, False),
                                 bb.processor.image_token, counts)
    fresh = pin.encode_text(bb.tokenizer, text, bb.image_token_id)
    assert first[0] == again[0] == text
    for a, b, c in zip(first[1], again[1], fresh):
        assert a.tolist() == b.tolist() == c.tolist()
    again[1][0][0, 0] = -1  # callers get their own tensors
    assert pin.prompt_tokens(bb, "walk to the door", 2, 18, False, counts)[1][0].tolist() == fresh[0].tolist()
    other = pin.prompt_tokens(bb, "walk to the window", 2, 18, False, counts)
    assert other[0] != text

"""Backbones: tiny variants of the three real model classes, processors, token counts."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.actions import ACTIONS
from panovln_cli.config.sections.policy import IMAGE_MAX_PIXELS, IMAGE_MIN_PIXELS, PolicyConfig
from panovln_cli.errors import ConfigError, DataError
from panovln_cli.policy import backbone as bbm
from panovln_cli.policy.processors import make_image_processor
from panovln_cli.policy.prompt import render_prompt
from panovln_cli.policy.tiny_tokenizer import SPECIAL_TOKENS, build_tiny_tokenizer

pytestmark = pytest.mark.usefixtures("one_torch_thread")


@pytest.fixture(scope="module", params=["qwen3_5", "qwen3_vl", "qwen2_5_vl"])
def tiny(request):
    return bbm.build_tiny_backbone(request.param, min_pixels=IMAGE_MIN_PIXELS, max_pixels=IMAGE_MAX_PIXELS)


def test_tiny_tokenizer_special_tokens_and_action_words():
    tok = build_tiny_tokenizer()
    for t in SPECIAL_TOKENS + ("<think>", "</think>"):
        ids = tok(t, add_special_tokens=False)["input_ids"]
        assert len(ids) == 1 and tok.convert_ids_to_tokens(ids[0]) == t
    for w in ACTIONS:  # inside the answer every word after the first has a leading space
        assert len(tok(" " + w, add_special_tokens=False)["input_ids"]) == 1
    text = "Instruction: walk past the sofa, then stop.\n<|im_end|>"
    assert tok.decode(tok(text)["input_ids"]) == text
    assert tok.eos_token == "<|im_end|>" and tok.pad_token == "<|endoftext|>"
    # byte-level: any text encodes without unknown tokens
    assert tok.decode(tok("Ünïcødé ☃ 42")["input_ids"]) == "Ünïcødé ☃ 42"


def test_tiny_backbone_real_classes_and_injection(tiny):
    kinds = {"qwen3_5": "Qwen3_5ForConditionalGeneration", "qwen3_vl": "Qwen3VLForConditionalGeneration",
             "qwen2_5_vl": "Qwen2_5_VLForConditionalGeneration"}
    assert type(tiny.model).__name__ == kinds[tiny.kind]
    rng = np.random.default_rng(0)
    imgs = [rng.integers(0, 255, (50, 128, 3), dtype=np.uint8), rng.integers(0, 255, (100, 256, 3), dtype=np.uint8)]
    text = render_prompt(tiny.processor, "walk forward", 1, 18)
    b = tiny.processor(text=[text], images=imgs, return_tensors="pt")
    with torch.no_grad():
        ref = tiny.model(**b).logits
        feats = tiny.encode_images(b["pixel_values"], b["image_grid_thw"])
        kw = {k: v for k, v in b.items() if k != "pixel_values"}
        got = tiny.model(**kw, mm_encoder_outputs=tiny.encoder_outputs(feats)).logits
    assert ref.shape[-1] == len(tiny.tokenizer)
    assert torch.equal(ref, got)  # precomputed features take exactly the model's own path
    n_img = int((b["input_ids"] == tiny.config.image_token_id).sum())
    assert sum(f.num_tokens for f in feats) == n_img
    assert all(f.rows * f.cols == f.num_tokens for f in feats)
    if tiny.kind == "qwen3_vl":
        assert feats[0].deepstack  # deepstack features travel with the merged tokens


@pytest.mark.parametrize("size,tokens,grid", [((960, 374), 360, (12, 30)), ((448, 174), 70, (5, 14))])
@pytest.mark.parametrize("limits", ["hub", "policy"])
def test_qwen3_5_processor_rounding_gives_paper_token_counts(size, tokens, grid, limits):
    spec = bbm.spec_for("qwen3_5")
    if limits == "hub":  # Qwen3.5's own preprocessor settings
        ip = make_image_processor(spec)
        assert ip.size["shortest_edge"] == 65536 and ip.size["longest_edge"] == 16777216
    else:
        ip = make_image_processor(spec, IMAGE_MIN_PIXELS, IMAGE_MAX_PIXELS)
    img = np.zeros((size[1], size[0], 3), dtype=np.uint8)
    out = ip(images=[img], return_tensors="pt")
    _t, h, w = out["image_grid_thw"][0].tolist()
    assert (h // 2, w // 2) == grid and h * w // 4 == tokens
    assert (h * 16, w * 16) == ({374: 384, 174: 160}[size[1]], size[0])  # 960x384, 448x160


def test_load_backbone_from_saved_dir_and_errors(tmp_path):
    bb = bbm.build_tiny_backbone("qwen3_5", min_pixels=IMAGE_MIN_PIXELS)
    bb.model.save_pretrained(tmp_path / "m")
    bb.processor.save_pretrained(tmp_path / "m")
    cfg = PolicyConfig(backbone="qwen3_5", dtype="float32", device="cpu")
    loaded = bbm.load_backbone(cfg, str(tmp_path / "m"))
    assert loaded.tokenizer.get_vocab() == bb.tokenizer.get_vocab()
    assert loaded.image_processor.size["shortest_edge"] == IMAGE_MIN_PIXELS
    sd, sd2 = bb.model.state_dict(), loaded.model.state_dict()
    assert all(torch.equal(sd[k], sd2[k]) for k in sd)
    with pytest.raises(ConfigError):
        bbm.load_backbone(PolicyConfig(backbone="qwen2_5_vl", dtype="float32", device="cpu"), str(tmp_path / "m"))
    with pytest.raises(DataError):
        bbm.load_backbone(cfg, str(tmp_path / "missing"))


def test_generate_takes_precomputed_features(tiny):
    rng = np.random.default_rng(1)
    img = rng.integers(0, 255, (100, 256, 3), dtype=np.uint8)
    b = tiny.processor(text=[render_prompt(tiny.processor, "stop here", 0, 18)], images=[img], return_tensors="pt")
    with torch.no_grad():
        ref = tiny.model.generate(**b, max_new_tokens=5, do_sample=False)
        feats = tiny.encode_images(b["pixel_values"], b["image_grid_thw"])
        kw = {k: v for k, v in b.items() if k != "pixel_values"}
        got = tiny.model.generate(**kw, mm_encoder_outputs=tiny.encoder_outputs(feats), max_new_tokens=5,
                                  do_sample=False)
    assert torch.equal(ref, got)


def test_dtype_device_and_attention_from_config():
    cfg = PolicyConfig(tiny=True, dtype="bfloat16", device="cpu", attn_implementation="eager")
    bb = bbm.load_backbone(cfg)
    assert bb.dtype == torch.bfloat16 and str(bb.device) == "cpu"
    assert bb.model.config._attn_implementation == "eager"
    assert bbm.resolve_dtype("auto", "cpu") == torch.float32
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError):
            bbm.resolve_device("cuda")


@pytest.mark.parametrize("kind", ["qwen3_5", "qwen3_vl", "qwen2_5_vl"])
def test_tiny_sizes_from_config_and_defaults(kind):
    from panovln_cli.config.sections.policy import TinySizes

    tok = build_tiny_tokenizer()
    default = bbm.tiny_config(kind, tok)
    assert default.text_config.hidden_size == bbm.TINY_TEXT_HIDDEN == TinySizes().text_hidden
    assert default.text_config.num_hidden_layers == bbm.TINY_TEXT_LAYERS == TinySizes().text_layers
    assert default.vision_config.depth == bbm.TINY_VISION_DEPTH == TinySizes().vision_depth
    sizes = TinySizes(text_hidden=96, text_layers=3, vision_hidden=48, vision_depth=2, linear_attention=False)
    c = bbm.tiny_config(kind, tok, sizes)
    assert (c.text_config.hidden_size, c.text_config.num_hidden_layers) == (96, 3)
    assert (c.vision_config.hidden_size, c.vision_config.depth, c.vision_config.out_hidden_size) == (48, 2, 96)
    assert c.text_config.num_attention_heads == 6
    if kind == "qwen3_5":
        assert default.text_config.layer_types == ["linear_attention", "full_attention"]
        assert c.text_config.layer_types == ["full_attention"] * 3
        hybrid = bbm.tiny_config(kind, tok, TinySizes(text_layers=4))
        assert hybrid.text_config.layer_types == ["linear_attention", "full_attention"] * 2
    with pytest.raises(ConfigError, match="tiny_size"):
        bbm.tiny_config(kind, tok, TinySizes(text_hidden=72))


def test_tiny_sizes_reach_the_built_model():
    cfg = PolicyConfig(tiny=True, dtype="float32", device="cpu",
                       tiny_size={"text_hidden": 96, "text_layers": 3, "vision_hidden": 48, "vision_depth": 2})
    bb = bbm.load_backbone(cfg)
    assert bb.hidden_size == 96 and len(bb.model.model.language_model.layers) == 3
    assert len(bb.vision.blocks) == 2


@pytest.mark.parametrize("kind", ["qwen3_5", "qwen3_vl", "qwen2_5_vl"])
def test_text_head_dim_overrides_the_language_model_heads(kind):
    from panovln_cli.config.sections.policy import TinySizes

    tok = build_tiny_tokenizer()
    default = bbm.tiny_config(kind, tok)
    assert getattr(default.text_config, "head_dim", None) in ({"qwen3_5": 32, "qwen3_vl": 16}.get(kind), None)
    if kind == "qwen2_5_vl":  # its attention ignores a configured head size: refused, not silently dropped
        with pytest.raises(ConfigError, match="text_head_dim"):
            bbm.tiny_config(kind, tok, TinySizes(text_head_dim=64))
        return
    c = bbm.tiny_config(kind, tok, TinySizes(text_head_dim=64, linear_attention=False))
    assert c.text_config.head_dim == 64
    cfg = PolicyConfig(tiny=True, dtype="float32", device="cpu", backbone=kind,
                       tiny_size={"text_head_dim": 64, "linear_attention": False})
    attn = bbm.load_backbone(cfg).model.model.language_model.layers[-1].self_attn
    heads = c.text_config.num_attention_heads
    assert attn.q_proj.out_features in (heads * 64, 2 * heads * 64)  # Qwen3.5 adds the output gate

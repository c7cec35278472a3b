"""VLM backbones: Qwen3.5-4B (default), Qwen3-VL-4B, Qwen2.5-VL-7B, and tiny random variants.

Every variant is the real transformers class (``Qwen3_5ForConditionalGeneration`` …) with its
processor and image processor; ``tiny`` variants only shrink the sizes and use the small
byte-level tokenizer of :mod:`.tiny_tokenizer`, so tests and the CPU pipeline run the real code.

Facts used (transformers 5.23 source):

* the vision tower's merger output is ``pooler_output``; ``Model.get_image_features`` splits it
  per image in prompt order (Qwen3-VL also returns per-layer ``deepstack_features``);
* ``forward`` takes precomputed ``mm_encoder_outputs={"image": BaseModelOutputWithPooling}``,
  which is how the policy injects fused / cached image features (:meth:`Backbone.encoder_outputs`);
* Qwen3.5 / Qwen3-VL patchify 16 px and merge 2×2 (one merged token = 32×32 px); Qwen2.5-VL 14 px
  (28×28 px). Images are resized to multiples of that factor within [min_pixels, max_pixels].
* processors (and the image-only variant used without torchvision) live in :mod:`.processors`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError, DataError, MissingDependencyError
from .image_processing import MergedGrid

log = logging.getLogger(__name__)

QWEN_VL_MEAN = (0.5, 0.5, 0.5)
OPENAI_CLIP_MEAN = (0.48145466, 0.4578275, 0.40821073)
OPENAI_CLIP_STD = (0.26862954, 0.26130258, 0.27577711)


@dataclass(frozen=True)
class BackboneSpec:
    kind: str
    default_model_id: str
    model_class: str
    config_class: str
    processor_class: str
    patch_size: int
    merge_size: int
    image_mean: tuple[float, float, float]
    image_std: tuple[float, float, float]
    hub_min_pixels: int  # the hub preprocessor's shortest_edge (min pixels)
    hub_max_pixels: int
    deepstack: bool = False

    @property
    def factor(self) -> int:
        """Pixels per merged token along each side (32 for Qwen3.5 / Qwen3-VL, 28 for Qwen2.5-VL)."""
        return self.patch_size * self.merge_size


SPECS: dict[str, BackboneSpec] = {
    "qwen3_5": BackboneSpec("qwen3_5", "Qwen/Qwen3.5-4B", "Qwen3_5ForConditionalGeneration", "Qwen3_5Config",
                            "Qwen3VLProcessor", 16, 2, QWEN_VL_MEAN, QWEN_VL_MEAN, 65536, 16777216),
    "qwen3_vl": BackboneSpec("qwen3_vl", "Qwen/Qwen3-VL-4B-Instruct", "Qwen3VLForConditionalGeneration",
                             "Qwen3VLConfig", "Qwen3VLProcessor", 16, 2, QWEN_VL_MEAN, QWEN_VL_MEAN,
                             65536, 16777216, deepstack=True),
    "qwen2_5_vl": BackboneSpec("qwen2_5_vl", "Qwen/Qwen2.5-VL-7B-Instruct", "Qwen2_5_VLForConditionalGeneration",
                               "Qwen2_5_VLConfig", "Qwen2_5_VLProcessor", 14, 2, OPENAI_CLIP_MEAN,
                               OPENAI_CLIP_STD, 3136, 12845056),
}

# tiny random variants: sizes small enough for CPU tests (< 1 s forward + generate)
TINY_TEXT_HIDDEN = 64
TINY_TEXT_LAYERS = 2
TINY_VISION_HIDDEN = 32
TINY_VISION_DEPTH = 1


def spec_for(kind: str) -> BackboneSpec:
    if kind not in SPECS:
        raise ConfigError(f"unknown backbone '{kind}'", where="policy.backbone", fix=f"use one of: {', '.join(SPECS)}")
    return SPECS[kind]


@dataclass
class ImageFeatures(MergedGrid):
    """One image's merged visual tokens (and Qwen3-VL deepstack features), in token order."""

    merged: Any  # torch.Tensor (n_tokens, hidden)
    grid_thw: tuple[int, int, int]  # patch grid (t, h, w)
    merge_size: int
    deepstack: tuple = field(default_factory=tuple)  # per deepstack layer: (n_tokens, hidden)

    @property
    def num_tokens(self) -> int:
        return int(self.merged.shape[0])

    def with_merged(self, merged: Any) -> ImageFeatures:
        return ImageFeatures(merged, self.grid_thw, self.merge_size, self.deepstack)


def _transformers_class(name: str):
    import transformers

    return getattr(transformers, name)


# --------------------------------------------------------------------------- configs


def _token_ids(tok) -> dict[str, int]:
    ids = {name: tok.convert_tokens_to_ids(t) for name, t in (
        ("image_token_id", "<|image_pad|>"), ("video_token_id", "<|video_pad|>"),
        ("vision_start_token_id", "<|vision_start|>"), ("vision_end_token_id", "<|vision_end|>"))}
    return ids


def tiny_config(kind: str, tokenizer, sizes: Any = None):
    """A random-weight config of ``kind`` with tiny sizes and ``tokenizer``'s vocabulary and ids.

    ``sizes`` (a ``policy.tiny_size`` section, or None for the defaults) sets the hidden sizes and
    depths; head counts follow from them (16-dim text heads, 16-dim vision heads); ``text_head_dim``
    overrides the language model's head size.
    """
    spec = spec_for(kind)
    v = len(tokenizer)
    th = int(getattr(sizes, "text_hidden", TINY_TEXT_HIDDEN))
    tl = int(getattr(sizes, "text_layers", TINY_TEXT_LAYERS))
    vh = int(getattr(sizes, "vision_hidden", TINY_VISION_HIDDEN))
    vd = int(getattr(sizes, "vision_depth", TINY_VISION_DEPTH))
    linear = bool(getattr(sizes, "linear_attention", True))
    head_dim = getattr(sizes, "text_head_dim", None)
    if th % 16 or vh % 16:
        raise ConfigError(f"tiny sizes text_hidden={th}, vision_hidden={vh} must be multiples of 16",
                          where="policy.tiny_size", fix="use 64, 96, 128, ... (16-dim attention heads)")
    n_heads = th // 16
    text_common = {"vocab_size": v, "hidden_size": th, "intermediate_size": 2 * th,
                       "num_hidden_layers": tl, "num_attention_heads": n_heads, "num_key_value_heads": max(1, n_heads // 2),
                       "bos_token_id": None, "eos_token_id": tokenizer.eos_token_id, "pad_token_id": tokenizer.pad_token_id,
                       "max_position_embeddings": 8192, "tie_word_embeddings": True}
    vision_common = {"depth": vd, "hidden_size": vh, "intermediate_size": 2 * vh,
                         "num_heads": vh // 16, "patch_size": spec.patch_size, "spatial_merge_size": spec.merge_size,
                         "temporal_patch_size": 2, "out_hidden_size": th}
    cls = _transformers_class(spec.config_class)
    if kind == "qwen3_5":
        text = dict(text_common, head_dim=32, linear_num_key_heads=2, linear_num_value_heads=4,
                    linear_key_head_dim=16, linear_value_head_dim=16,
                    layer_types=(["linear_attention", "full_attention"] * tl)[:tl] if linear else ["full_attention"] * tl,
                    rope_parameters={"rope_type": "default", "rope_theta": 10_000_000.0, "mrope_section": [2, 1, 1],
                                     "mrope_interleaved": True, "partial_rotary_factor": 0.25})
        vision = dict(vision_common, num_position_embeddings=256)
    elif kind == "qwen3_vl":
        text = dict(text_common, head_dim=16,
                    rope_parameters={"rope_type": "default", "rope_theta": 5_000_000.0, "mrope_section": [4, 2, 2],
                                     "mrope_interleaved": True})
        vision = dict(vision_common, num_position_embeddings=256, deepstack_visual_indexes=[0])
    else:
        text = dict(text_common, rope_parameters={"rope_type": "default", "rope_theta": 1_000_000.0,
                                                  "mrope_section": [4, 2, 2]})
        vision = dict(vision_common, window_size=112, fullatt_block_indexes=list(range(vd)))
    if head_dim is not None:
        if kind == "qwen2_5_vl":
            raise ConfigError("Qwen2.5-VL's attention derives its head size from hidden size / heads",
                              where="policy.tiny_size.text_head_dim", fix="leave it unset for policy.backbone=qwen2_5_vl")
        text["head_dim"] = int(head_dim)
    return cls(text_config=text, vision_config=vision, tie_word_embeddings=True, **_token_ids(tokenizer))


# --------------------------------------------------------------------------- the backbone


@dataclass
class InputSide:
    """What input preparation needs of a backbone (processor + image token id): small and picklable,
    for DataLoader workers that must not carry the model."""

    processor: Any
    image_token_id: int

    @property
    def tokenizer(self):
        return self.processor.tokenizer

    @property
    def image_processor(self):
        return self.processor.image_processor


class Backbone:
    """A loaded VLM + processor with the hooks the policy needs (per-image features, injection)."""

    def __init__(self, model, processor, spec: BackboneSpec, source: str):
        from .patch_embed import linearise_patch_embeds

        linearise_patch_embeds(model)
        self.model = model
        self.processor = processor
        self.spec = spec
        self.source = source

    @property
    def kind(self) -> str:
        return self.spec.kind

    @property
    def tokenizer(self):
        return self.processor.tokenizer

    @property
    def image_processor(self):
        return self.processor.image_processor

    @property
    def config(self):
        return self.model.config

    @property
    def image_token_id(self) -> int:
        return int(self.model.config.image_token_id)

    def input_side(self) -> InputSide:
        return InputSide(self.processor, self.image_token_id)

    @property
    def hidden_size(self) -> int:
        return int(self.model.config.text_config.hidden_size)

    @property
    def vision(self):
        return self.model.model.visual

    @property
    def device(self):
        return next(self.model.parameters()).device

    @property
    def dtype(self):
        return next(self.model.parameters()).dtype

    def encode_images(self, pixel_values, image_grid_thw) -> list[ImageFeatures]:
        """Run the vision tower once on the images' patches; one :class:`ImageFeatures` per image."""
        out = self.model.model.get_image_features(pixel_values.to(self.device), image_grid_thw.to(self.device),
                                                  return_dict=True)
        merged = out.pooler_output
        deep = getattr(out, "deepstack_features", None) or []
        grids = [tuple(int(x) for x in g) for g in image_grid_thw.tolist()]
        m = self.spec.merge_size
        return [ImageFeatures(merged[i], grids[i], m, tuple(layer[i] for layer in deep)) for i in range(len(grids))]

    def encoder_outputs(self, feats: list[ImageFeatures]) -> dict[str, Any]:
        """``mm_encoder_outputs`` for forward/generate from per-image features (prompt order)."""
        merged = tuple(f.merged for f in feats)
        if self.spec.deepstack:
            from transformers.models.qwen3_vl.modeling_qwen3_vl import BaseModelOutputWithDeepstackFeatures

            n_layers = len(feats[0].deepstack) if feats else 0
            deep = [tuple(f.deepstack[k] for f in feats) for k in range(n_layers)]
            return {"image": BaseModelOutputWithDeepstackFeatures(pooler_output=merged, deepstack_features=deep)}
        from transformers.modeling_outputs import BaseModelOutputWithPooling

        return {"image": BaseModelOutputWithPooling(pooler_output=merged)}


def resolve_dtype(name: str, device: str):
    import torch

    if name == "auto":
        return torch.bfloat16 if str(device).startswith("cuda") else torch.float32
    return {"bfloat16": torch.bfloat16, "float16": torch.float16, "float32": torch.float32}[name]


def resolve_device(name: str) -> str:
    import torch

    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"device '{name}' requested but CUDA is not available", where="policy.device",
                          fix="use --set policy.device=cpu (and a tiny model), or run on a GPU machine")
    return name


def build_tiny_backbone(kind: str, seed: int = 0, dtype=None, device: str = "cpu",
                        attn_implementation: str | None = "sdpa", min_pixels: int | None = None,
                        max_pixels: int | None = None, sizes: Any = None) -> Backbone:
    import torch

    from .processors import build_tiny_processor

    proc = build_tiny_processor(kind, min_pixels, max_pixels)
    config = tiny_config(kind, proc.tokenizer, sizes)
    if attn_implementation:
        config._attn_implementation = attn_implementation
    model_cls = _transformers_class(spec_for(kind).model_class)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        model = model_cls(config)
    model = model.to(device=device, dtype=dtype or torch.float32).eval()
    return Backbone(model, proc, spec_for(kind), f"tiny:{kind}")


def load_backbone(cfg, source: str | None = None) -> Backbone:
    """The backbone of ``cfg`` (a PolicyConfig): a tiny random one, or weights from ``source``.

    ``source`` (else ``cfg.model_id``) is a local directory or a hub id. A local directory is
    checked to hold a model of ``cfg.backbone``'s type.
    """
    spec = spec_for(cfg.backbone)
    device = resolve_device(cfg.device)
    dtype = resolve_dtype(cfg.dtype, device)
    if source is None and cfg.tiny:
        return build_tiny_backbone(cfg.backbone, seed=cfg.seed, dtype=dtype, device=device,
                                   attn_implementation=cfg.attn_implementation,
                                   min_pixels=cfg.image_min_pixels, max_pixels=cfg.image_max_pixels,
                                   sizes=getattr(cfg, "tiny_size", None))
    model_id = cfg.model_id
    if not model_id or (model_id == SPECS["qwen3_5"].default_model_id and spec.kind != "qwen3_5"):
        model_id = spec.default_model_id  # backbone switched, model_id left at the Qwen3.5 default
    src = source or model_id
    from transformers import AutoConfig

    try:
        hf_cfg = AutoConfig.from_pretrained(src)
    except OSError as e:
        raise DataError(f"cannot load a model config from '{src}': {e}", where="policy.model_id / --checkpoint",
                        fix="pass a local directory with config.json, or a hub id that is in the local HF cache "
                            "(set HF_HUB_OFFLINE=0 to download)") from e
    if getattr(hf_cfg, "model_type", None) != spec.kind:
        raise ConfigError(f"'{src}' holds a '{getattr(hf_cfg, 'model_type', '?')}' model, not '{spec.kind}'",
                          where="policy.backbone", fix=f"set policy.backbone={hf_cfg.model_type} or use a matching model")
    kw: dict[str, Any] = {"dtype": dtype}
    if cfg.attn_implementation:
        kw["attn_implementation"] = cfg.attn_implementation
    try:
        model = _transformers_class(spec.model_class).from_pretrained(src, **kw)
    except ImportError as e:
        if cfg.attn_implementation == "flash_attention_2":
            raise MissingDependencyError("flash-attn", install="pip install flash-attn --no-build-isolation",
                                         purpose="policy.attn_implementation=flash_attention_2") from e
        raise
    except Exception as e:  # missing, truncated or corrupt weights (OSError, SafetensorError, ...)
        if not isinstance(e, (OSError, ValueError, RuntimeError)) and type(e).__name__ != "SafetensorError":
            raise
        raise DataError(f"cannot load the model weights from '{src}': {type(e).__name__}: {e}",
                        where=str(Path(src) / "model.safetensors") if Path(src).is_dir() else src,
                        fix="the checkpoint is incomplete or corrupt: copy it again or re-save it (training "
                            "writes OUT/final and OUT/checkpoints/step-N atomically; pick another one)") from e
    model = model.to(device).eval()
    from .processors import load_processor, set_pixel_limits

    processor = load_processor(src, spec)
    set_pixel_limits(processor, cfg.image_min_pixels, cfg.image_max_pixels)
    return Backbone(model, processor, spec, src)

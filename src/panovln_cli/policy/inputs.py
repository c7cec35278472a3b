"""Policy inputs: image preparation, history sampling, token layout, inference and training batches.

Appendix A: the current ERP is resized to 960×480 and history ERPs to 448×224, *then* 20° are
cropped at each pole (960×374, 448×174); the processor rounds to multiples of 32 px (Qwen3.5),
960×384 → 12×30 = 360 merged tokens and 448×160 → 5×14 = 70. The geometry encoder sees the full
(uncropped) current panorama at 1036×518, rendered at that size when the encoder is on
(:func:`.geometry_inputs.current_render_size`; the 960×480 current image is downsized from it). Up to M = 10 history frames are sampled uniformly from
the latest 100 observations before the current one. All sizes come from ``PolicyConfig``.

Images are processed one by one by the model's image processor (so a history frame's pixels and
vision features can be cached, :mod:`.history_cache`), and the chat text's image pads are expanded
exactly as the Qwen-VL processors do (one ``<|image_pad|>`` per merged token).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import erp
from ..errors import DataError
from .geometry_inputs import geometry_image
from .image_checks import check_rgb, is_erp
from .image_processing import ProcessedImage, process_image
from .prompt import render_prompt

IGNORE_INDEX = -100


# --------------------------------------------------------------------------- history sampling


def history_indices(step: int, max_frames: int, window: int, mode: str = "grid") -> list[int]:
    """Indices of the history frames among the ``window`` observations before ``step``.

    ``step`` is the current frame's index (frames ``0..step-1`` are the past). Deterministic; the
    one rule of training samples, DAgger, evaluation and the robot server. With ``n`` available
    frames (the latest ``min(window, step)``), exactly ``min(max_frames, n)`` are returned — all of
    them while ``n <= max_frames`` (Appendix A: up to M = 10 from the latest 100).

    ``grid``: a grid of stride ``s = n // max_frames`` anchored to absolute step numbers (frames
    ``0, s, 2s, ...``); its ``g`` points inside the window (``max_frames <= g < 2·max_frames``) are
    all taken when ``g == max_frames`` (always, once a 100-frame window is full) and otherwise
    ``max_frames`` of them evenly by rank, oldest and newest included. The picks span the whole
    window (first within ``s`` of its start, last within ``s`` of ``step``), are spaced ``s`` or
    ``2s`` apart, and stay on the same absolute grid from call to call, which is what lets the
    history cache reuse their vision features (``benchmarks/bench_history_cache.py``).
    ``linspace``: ``max_frames`` evenly spaced frames from the oldest to the newest available one
    (uniform, but shifted with every call, so little is reused).
    """
    if step <= 0 or max_frames <= 0:
        return []
    lo = max(0, step - int(window))
    n = step - lo
    if n <= max_frames:
        return list(range(lo, step))
    if mode == "linspace":
        pick = np.linspace(lo, step - 1, max_frames).round().astype(int)
        return sorted({int(i) for i in pick})
    if mode != "grid":
        raise ValueError(f"unknown history sampling '{mode}' (grid | linspace)")
    s = n // max_frames
    grid = list(range(math.ceil(lo / s) * s, step, s))
    if len(grid) == max_frames:
        return grid
    ranks = np.linspace(0, len(grid) - 1, max_frames).round().astype(int)
    return [grid[int(r)] for r in ranks]


# --------------------------------------------------------------------------- images


def perspective_view(img: np.ndarray, hfov_deg: float, size: tuple[int, int]) -> np.ndarray:
    """The 90° (``hfov_deg``) forward view of an ERP, or a given perspective image resized to ``size``."""
    if is_erp(img):
        return erp.erp_to_perspective(img, hfov_deg, size[0], size[1])
    return erp.resize(img, size[0], size[1])


def prepare_image(img: np.ndarray, cfg: Any, current: bool) -> np.ndarray:
    """The visual-encoder input for one frame (before the processor's multiple-of-32 rounding)."""
    img = check_rgb(img, "current observation" if current else "history frame")
    if cfg.observation == "perspective":
        return perspective_view(img, cfg.perspective_hfov_deg,
                                cfg.perspective_current_size if current else cfg.perspective_history_size)
    if not is_erp(img):
        raise DataError(f"ERP observations must be 2:1, got {img.shape[1]}x{img.shape[0]}", where="PolicyInput",
                        fix="render panoramas, or set policy.observation=perspective")
    size = cfg.current_erp_size if current else cfg.history_erp_size
    return erp.prepare_erp(img, tuple(size), cfg.pole_crop_deg)


def lat_range(cfg: Any, current: bool = True) -> tuple[float, float]:
    """Latitude (top, bottom) spanned by the cropped ERP the encoder sees (the processor only stretches it)."""
    size = cfg.current_erp_size if current else cfg.history_erp_size
    return erp.cropped_lat_range(int(size[1]), cfg.pole_crop_deg)


# --------------------------------------------------------------------------- text


def expand_image_pads(text: str, image_token: str, counts: Sequence[int]) -> str:
    """Replace the i-th ``image_token`` by ``counts[i]`` copies (what the Qwen-VL processors do)."""
    pieces = text.split(image_token)
    if len(pieces) - 1 != len(counts):
        raise ValueError(f"prompt has {len(pieces) - 1} image placeholders for {len(counts)} images")
    out = [pieces[0]]
    for n, piece in zip(counts, pieces[1:]):
        out.append(image_token * int(n))
        out.append(piece)
    return "".join(out)


def encode_text(tokenizer: Any, text: str, image_token_id: int):
    """input_ids, attention_mask, mm_token_type_ids (1 at image pads) as (1, L) tensors."""
    import torch

    ids = tokenizer(text, add_special_tokens=False)["input_ids"]
    t = torch.tensor([ids], dtype=torch.long)
    return t, torch.ones_like(t), (t == image_token_id).to(torch.int32)


# --------------------------------------------------------------------------- one call

_PROMPTS: OrderedDict = OrderedDict()  # (tokenizer id, instruction, layout) -> (tokenizer, text, tensors)
PROMPT_CACHE_SIZE = 256


def prompt_tokens(backbone: Any, instruction: str, n_history: int, horizon: int, perspective: bool,
                  counts: Sequence[int]) -> tuple[str, tuple[Any, Any, Any]]:
    """The chat prompt of one call with its image pads expanded, tokenised: (text, (input_ids,
    attention_mask, mm_token_type_ids)). Memoised: an episode's calls share the instruction and go
    through a handful of history lengths, so the template and tokenizer run a few times per episode."""
    processor = backbone.processor
    tok = backbone.tokenizer
    image_id = _image_token_id(backbone)
    key = (id(tok), id(processor), instruction, int(n_history), int(horizon), bool(perspective),
           tuple(int(c) for c in counts), image_id)
    hit = _PROMPTS.get(key)
    if hit is not None and hit[0] is tok and hit[1] is processor:
        _PROMPTS.move_to_end(key)
        text, tensors = hit[2], hit[3]
    else:
        text = render_prompt(processor, instruction, n_history, horizon, perspective)
        text = expand_image_pads(text, getattr(processor, "image_token", "<|image_pad|>"), counts)
        tensors = encode_text(tok, text, image_id)
        _PROMPTS[key] = (tok, processor, text, tensors)
        while len(_PROMPTS) > PROMPT_CACHE_SIZE:
            _PROMPTS.popitem(last=False)
    return text, tuple(t.clone() for t in tensors)



def _image_token_id(backbone: Any) -> int:
    """The image pad id of a Backbone, its ``input_side()``, or any view with ``config.image_token_id``."""
    tid = getattr(backbone, "image_token_id", None)
    return int(tid if tid is not None else backbone.config.image_token_id)


@dataclass
class CallInputs:
    """Everything one policy call feeds the model (images in prompt order: history…, current)."""

    input_ids: Any
    attention_mask: Any
    mm_token_type_ids: Any
    image_grid_thw: Any  # (n_images, 3)
    images: list[ProcessedImage | None]  # None where the caller supplies cached features
    history_indices: list[int]
    current_rows: int
    current_cols: int
    lat_top: float | None  # None in perspective mode
    lat_bottom: float | None
    geometry_input: np.ndarray | None = None
    prompt_text: str = ""
    extras: dict = field(default_factory=dict)

    @property
    def current_tokens(self) -> int:
        return self.current_rows * self.current_cols

    @property
    def image_tokens(self) -> list[int]:
        return [int(t * h * w) // 4 for t, h, w in self.image_grid_thw.tolist()]

    @property
    def visual_tokens(self) -> int:
        """N_c + M·N_h of this call."""
        return sum(self.image_tokens)

    def budget(self) -> dict[str, Any]:
        toks = self.image_tokens
        return {"visual_tokens": self.visual_tokens, "current_tokens": toks[-1],
                "history_tokens": toks[:-1], "history_frames": list(self.history_indices),
                "prompt_tokens": int(self.input_ids.shape[1])}


def build_call_inputs(backbone: Any, cfg: Any, instruction: str, current: np.ndarray,
                      history: Sequence[np.ndarray], history_idx: Sequence[int],
                      processed_history: Sequence[ProcessedImage | None] | None = None,
                      history_grids: Sequence[tuple[int, int, int]] | None = None,
                      geometry_cfg: Any = None, depth: np.ndarray | None = None) -> CallInputs:
    """Prompt + images of one call (``backbone``: a Backbone or its picklable ``input_side()``).
    ``history`` are raw frames (or None where ``history_grids``
    gives a cached frame's grid, so it is not processed again)."""
    import torch

    perspective = cfg.observation == "perspective"
    ip = backbone.image_processor
    hist_proc: list[ProcessedImage | None] = []
    grids: list[tuple[int, int, int]] = []
    for i, frame in enumerate(history):
        if history_grids is not None and history_grids[i] is not None:
            hist_proc.append(None)
            grids.append(tuple(history_grids[i]))
            continue
        p = processed_history[i] if processed_history is not None and processed_history[i] is not None else \
            process_image(ip, prepare_image(frame, cfg, current=False))
        hist_proc.append(p)
        grids.append(p.grid_thw)
    cur = process_image(ip, prepare_image(current, cfg, current=True))
    grids.append(cur.grid_thw)
    m = cur.merge_size
    counts = [t * h * w // (m * m) for t, h, w in grids]
    text, (ids, mask, mm) = prompt_tokens(backbone, instruction, len(history), cfg.horizon, perspective, counts)
    top, bottom = (None, None) if perspective else lat_range(cfg, current=True)
    geo = None
    if geometry_cfg is not None and not perspective:
        geo = geometry_image(current, geometry_cfg, depth)
    return CallInputs(ids, mask, mm, torch.tensor(grids, dtype=torch.long), hist_proc + [cur],
                      list(history_idx), cur.rows, cur.cols, top, bottom, geo, text)


# --------------------------------------------------------------------------- training


def build_training_example(backbone: Any, cfg: Any, instruction: str, current: np.ndarray,
                           history: Sequence[np.ndarray], target: Sequence[str],
                           vocab: Any = None, geometry_cfg: Any = None,
                           depth: np.ndarray | None = None) -> dict[str, Any]:
    """One teacher-forcing example (Eq. 1): chat prompt + images + the target ``"w1 w2 … wH"``.

    ``labels`` are ``-100`` everywhere except the action-word tokens. The answer's token ids are
    the per-word ids decoding scores (:class:`.decoding.ActionVocabulary`), so training and
    inference see the same sequence. ``history`` are the already-sampled raw frames (oldest first;
    sample them with :func:`history_indices`). ``backbone`` may be ``Backbone.input_side()``, which
    pickles without the model (DataLoader workers).
    """
    import torch

    from .decoding import ActionVocabulary

    if len(target) != cfg.horizon:
        raise DataError(f"target has {len(target)} actions, policy.horizon is {cfg.horizon}",
                        where="training sample", fix="pad targets with stop to H (actions.pad_with_stop)")
    vocab = vocab or ActionVocabulary.from_tokenizer(backbone.tokenizer)
    call = build_call_inputs(backbone, cfg, instruction, current, history, list(range(len(history))),
                             geometry_cfg=geometry_cfg, depth=depth)
    answer: list[int] = []
    for i, w in enumerate(target):
        answer += vocab.word_ids(w, i)
    eos = [backbone.tokenizer.convert_tokens_to_ids("<|im_end|>")]
    prompt = call.input_ids[0].tolist()
    ids = torch.tensor(prompt + answer + eos, dtype=torch.long)
    labels = torch.tensor([IGNORE_INDEX] * len(prompt) + answer + [IGNORE_INDEX], dtype=torch.long)
    return {
        "input_ids": ids, "labels": labels, "attention_mask": torch.ones_like(ids),
        "mm_token_type_ids": (ids == _image_token_id(backbone)).to(torch.int32),
        "pixel_values": torch.cat([p.pixel_values for p in call.images], dim=0),
        "image_grid_thw": call.image_grid_thw,
        "current_rows": call.current_rows, "current_cols": call.current_cols,
        "lat_top": call.lat_top, "lat_bottom": call.lat_bottom,
        "geometry_input": call.geometry_input, "visual_tokens": call.visual_tokens,
    }


def collate_training(examples: Sequence[dict[str, Any]], pad_token_id: int) -> dict[str, Any]:
    """Right-pad a list of :func:`build_training_example` outputs into one batch.

    ``current_image_index[b]`` is the global index (over the batch's images) of sample b's
    current image — the last image of each sample; fusion is applied there only.
    """
    import torch

    if not examples:
        raise ValueError("empty batch")
    n = max(int(e["input_ids"].shape[0]) for e in examples)

    def pad(key: str, value: int, dtype) -> Any:
        out = torch.full((len(examples), n), value, dtype=dtype)
        for b, e in enumerate(examples):
            out[b, : e[key].shape[0]] = e[key]
        return out

    cur_idx, count = [], 0
    for e in examples:
        count += int(e["image_grid_thw"].shape[0])
        cur_idx.append(count - 1)
    geo = [e["geometry_input"] for e in examples]
    return {
        "input_ids": pad("input_ids", pad_token_id, torch.long),
        "labels": pad("labels", IGNORE_INDEX, torch.long),
        "attention_mask": pad("attention_mask", 0, torch.long),
        "mm_token_type_ids": pad("mm_token_type_ids", 0, torch.int32),
        "pixel_values": torch.cat([e["pixel_values"] for e in examples], dim=0),
        "image_grid_thw": torch.cat([e["image_grid_thw"] for e in examples], dim=0),
        "current_image_index": cur_idx,
        "current_layout": [(e["current_rows"], e["current_cols"], e["lat_top"], e["lat_bottom"]) for e in examples],
        "geometry_input": None if any(g is None for g in geo) else np.stack(geo),
    }

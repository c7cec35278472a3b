"""Prompt-prefix KV caching (``policy.prefix_cache``): the text before a call's first image is computed once.

Every call of an episode starts with the same text: the system turn and ``Instruction: …`` (the first
call, without history, reads ``Current observation`` after it, later calls ``History memory …``: two
prefixes per episode). On the tiny CPU model that text is ~60% of the ~300 prompt tokens, and a
prefill's cost is its token count (attention is compute-bound there: ``benchmarks/bench_policy.py``).
Its keys and values depend only on those tokens (causal attention, text positions 0..n-1), so they are
computed once per episode and prefix, and each call prefills only its suffix (the images and the
closing text) on top of them. The result equals the full prefill within float tolerance
(``tests/policy/test_prefix_cache.py``).

Batched calls (``eval.batch``, the server) stack the episodes' prefixes left-padded to the longest, and
their suffixes left-padded to the longest after them; the attention mask marks both pad runs and the
suffix tokens keep their own M-RoPE positions, so every sample sees exactly its own tokens in order.

Only for models whose layers are all full attention (the tiny presets, Qwen3-VL, Qwen2.5-VL): a
linear-attention layer (Qwen3.5's Gated DeltaNet) keeps a recurrent state that pads between prefix
and suffix would change, so such models prefill whole prompts as before.

Entries are per episode (dropped by :meth:`PrefixKVCache.reset`, which ``PanoVLNPolicy.reset`` calls at
every episode start), so weights updated between episodes (DAgger) never meet stale keys and values.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any

MIN_PREFIX_TOKENS = 8  # shorter shared text is not worth a separate forward
PREFIX_CACHE_EPISODES = 64  # episodes (sessions) whose prefixes are kept; at least 2x the batch


def supports_prefix_cache(model: Any) -> bool:
    """Whether ``model``'s text layers are all full attention (keys/values are all a prefix leaves)."""
    cfg = getattr(model, "config", None)
    text = getattr(cfg, "text_config", None) or cfg
    types = getattr(text, "layer_types", None)
    return cfg is not None and (not types or all(t == "full_attention" for t in types))


def make_prefix_cache(network: Any, cfg: Any, vocab: Any) -> PrefixKVCache | None:
    """The cache for a policy (``policy.prefix_cache``) where its model supports it, else ``None``."""
    if not cfg.prefix_cache or not vocab.single_token or not supports_prefix_cache(network.vlm):
        return None
    return PrefixKVCache()


def text_prefix_length(prefill: dict[str, Any]) -> int:
    """Tokens before the prompt's first image token (``mm_token_type_ids`` 0), the whole prompt if none."""
    mm = prefill["mm_token_type_ids"][0]
    nz = mm.nonzero()
    return int(nz[0, 0]) if len(nz) else int(mm.shape[0])


@dataclass(frozen=True)
class PrefixKV:
    """The keys/values of a prompt's first ``length`` tokens, per layer ``(1, kv_heads, length, head_dim)``."""

    ids: tuple[int, ...]
    layers: tuple[tuple[Any, Any], ...]

    @property
    def length(self) -> int:
        return len(self.ids)


@dataclass
class PrefixStats:
    hits: int = 0
    misses: int = 0
    tokens_reused: int = 0

    def as_dict(self) -> dict[str, int]:
        return {"hits": self.hits, "misses": self.misses, "tokens_reused": self.tokens_reused}


@dataclass
class PrefixKVCache:
    """Per-episode prefixes of the prompt, computed on first use."""

    max_episodes: int = PREFIX_CACHE_EPISODES
    entries: OrderedDict = field(default_factory=OrderedDict)  # episode -> {prefix ids: PrefixKV}
    stats: PrefixStats = field(default_factory=PrefixStats)

    def reset(self, episode: Hashable | None = None) -> None:
        """Forget ``episode``'s prefixes (``None``: all)."""
        if episode is None:
            self.entries.clear()
        else:
            self.entries.pop(episode, None)

    def lookup(self, model: Any, episode: Hashable, prefill: dict[str, Any]) -> PrefixKV | None:
        """The prefix of ``prefill`` for ``episode``, computed now if new; ``None`` when the prompt has no
        usable prefix (too short, no explicit positions, or positions that are not 0..n-1)."""
        n = text_prefix_length(prefill)
        if n < MIN_PREFIX_TOKENS or n >= int(prefill["input_ids"].shape[1]) or "position_ids" not in prefill:
            return None
        ids = tuple(int(x) for x in prefill["input_ids"][0, :n].tolist())
        per_episode = self.entries.get(episode)
        if per_episode is not None:
            self.entries.move_to_end(episode)
            hit = per_episode.get(ids)
            if hit is not None:
                self.stats.hits += 1
                self.stats.tokens_reused += n
                return hit
        entry = compute_prefix(model, prefill, n)
        if entry is None:
            return None
        self.stats.misses += 1
        self.entries.setdefault(episode, {})[ids] = entry
        self.entries.move_to_end(episode)
        while len(self.entries) > self.max_episodes:
            self.entries.popitem(last=False)
        return entry


def compute_prefix(model: Any, prefill: dict[str, Any], n: int) -> PrefixKV | None:
    """Run the model on the prompt's first ``n`` (text) tokens alone and keep their keys/values."""
    import torch

    from .decoding import output_cache

    pos = prefill["position_ids"][:, :, :n]
    if not torch.equal(pos, torch.arange(n, device=pos.device, dtype=pos.dtype).expand_as(pos)):
        return None  # not plain text positions: leave this prompt to the full prefill
    ids = prefill["input_ids"][:, :n]
    with torch.inference_mode():
        out = model(input_ids=ids, attention_mask=prefill["attention_mask"][:, :n], position_ids=pos,
                    mm_token_type_ids=prefill["mm_token_type_ids"][:, :n], use_cache=True, logits_to_keep=1)
    cache = output_cache(out)
    layers = tuple((layer.keys, layer.values) for layer in cache.layers)
    return PrefixKV(tuple(int(x) for x in ids[0].tolist()), layers)


def prefill_with_prefixes(model: Any, prefills: Sequence[dict[str, Any]], prefixes: Sequence[PrefixKV],
                          pad_token_id: int, cache_kw: str) -> tuple[Any, Any, Any]:
    """The batched prefill of ``prefills`` on top of their ``prefixes``.

    Returns (model output, attention mask (B, P + S) over prefix pads/prefix/suffix pads/suffix,
    real lengths (B,)). Every sample's last real token is the batch's last position, as in the full
    left-padded prefill, so decoding appends in step."""
    import torch
    from transformers import DynamicCache

    from .decoding import _concat_encoder_outputs

    b = len(prefills)
    dev = prefills[0]["input_ids"].device
    plen = [p.length for p in prefixes]
    slen = [int(f["input_ids"].shape[1]) - n for f, n in zip(prefills, plen)]
    pmax, smax = max(plen), max(slen)
    ids = torch.full((b, smax), int(pad_token_id), dtype=torch.long, device=dev)
    mask = torch.zeros((b, pmax + smax), dtype=torch.long, device=dev)
    mm = torch.zeros((b, smax), dtype=prefills[0]["mm_token_type_ids"].dtype, device=dev)
    pos = torch.zeros((3, b, smax), dtype=prefills[0]["position_ids"].dtype, device=dev)
    for i, (f, n, s) in enumerate(zip(prefills, plen, slen)):
        ids[i, smax - s:] = f["input_ids"][0, n:]
        mask[i, pmax - n:pmax] = f["attention_mask"][0, :n]
        mask[i, pmax + smax - s:] = f["attention_mask"][0, n:]
        mm[i, smax - s:] = f["mm_token_type_ids"][0, n:]
        pos[:, i, smax - s:] = f["position_ids"][:, 0, n:]
    cache = DynamicCache(config=model.config)
    for layer in range(len(prefixes[0].layers)):
        k0, v0 = prefixes[0].layers[layer]
        keys = k0.new_zeros((b, k0.shape[1], pmax, k0.shape[3]))
        values = v0.new_zeros((b, v0.shape[1], pmax, v0.shape[3]))
        for i, p in enumerate(prefixes):
            k, v = p.layers[layer]
            keys[i, :, pmax - p.length:] = k[0]
            values[i, :, pmax - p.length:] = v[0]
        cache.update(keys, values, layer)
    kw: dict[str, Any] = {"input_ids": ids, "attention_mask": mask, "mm_token_type_ids": mm, "position_ids": pos,
                          cache_kw: cache}
    if all("image_grid_thw" in f for f in prefills):
        kw["image_grid_thw"] = torch.cat([f["image_grid_thw"] for f in prefills], dim=0)
    if all("mm_encoder_outputs" in f for f in prefills):
        kw["mm_encoder_outputs"] = _concat_encoder_outputs([f["mm_encoder_outputs"] for f in prefills])
    out = model(**kw, use_cache=True, logits_to_keep=1)
    lengths = torch.tensor([n + s for n, s in zip(plen, slen)], dtype=torch.long)
    return out, mask, lengths

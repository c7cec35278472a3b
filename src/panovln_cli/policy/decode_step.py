"""One network's side of batched single-token decoding: its prefill and cached decoding steps (issue 15).

A decoding step of :func:`.decoding.greedy_decode_batch` feeds one action token per sample after the
KV cache. Through the full ``…ForConditionalGeneration`` it pays, at every step, for the multimodal
wrapper (no images at that point), the cache-argument deprecation shim, output capturing and the
causal-mask builder, which on the tiny CPU model is a sixth of a step. :class:`TextDecodeStep` runs
the same step as the wrapped model does it — the input embedding, the model's own language model
with the same position ids and cache, the LM head on the last position — and hands the language
model its padding mask ready-made, as the 4-D boolean mask transformers' SDPA path builds for a
one-token query (``create_causal_mask`` returns a 4-D mask as it is; the recurrent layers of Qwen3.5
ignore it, as they ignore a decoded token's mask anyway). Same logits, bit for bit
(``tests/policy/test_decode_step.py`` checks them against the full forward, and the mask against
``create_causal_mask``, on each backbone).

It is used only where that equivalence is known: the SDPA attention implementation and language
models whose layers are full (or linear) attention; anything else (eager or flash attention, sliding
windows, another architecture) takes the full forward.

:class:`DecodeStream` is one network's state through a decode (prefill, cache, mask, M-RoPE positions,
the step above); several streams decode in lockstep for ``policy.ensemble`` and ``policy.mirror_tta``
(:class:`StreamInputs`, each reading the action words through its own permutation), their word scores
combined by :func:`mixture_scores`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

FAST_LAYER_TYPES = frozenset({"full_attention", "linear_attention"})  # linear: Qwen3.5's Gated DeltaNet


def _text_config(model: Any) -> Any:
    cfg = model.config
    return getattr(cfg, "text_config", cfg)


def fast_step_supported(model: Any) -> bool:
    """Whether :class:`TextDecodeStep` reproduces ``model``'s own decoding forward (see the module)."""
    inner = getattr(model, "model", None)
    lm = getattr(inner, "language_model", None)
    if lm is None or getattr(model, "lm_head", None) is None or not hasattr(inner, "get_input_embeddings"):
        return False
    tcfg = _text_config(model)
    impl = getattr(tcfg, "_attn_implementation", None) or getattr(model.config, "_attn_implementation", None)
    if impl != "sdpa":
        return False
    types = getattr(tcfg, "layer_types", None) or ["full_attention"]
    if not set(types) <= FAST_LAYER_TYPES:
        return False
    return not getattr(tcfg, "use_sliding_window", False)


class TextDecodeStep:
    """Decoding forwards of one batch: ``step(ids (B, 1), cache, position_ids) -> (logits (B, V), cache)``.

    ``mask`` is the batch's 2-D padding mask after the prefill (``None`` when nothing is padded);
    each step appends one attended position, as the full forward's growing mask does."""

    def __init__(self, model: Any, mask: Any, steps: int):
        import torch

        self.embed = model.model.get_input_embeddings()
        self.lm = model.model.language_model
        self.head = model.lm_head
        from .decoding import cache_kwarg

        self.kw = cache_kwarg(self.lm)
        self.mask = None
        if mask is not None:
            b, n = mask.shape
            self.mask = torch.cat([mask.bool(), mask.new_ones((b, steps), dtype=torch.bool)], dim=1)
        self.length = 0 if mask is None else int(mask.shape[1])

    def next_mask(self) -> Any:
        """The (B, 1, 1, kv) boolean mask of the next one-token step (True: attend); ``None`` unpadded."""
        self.length += 1
        return None if self.mask is None else self.mask[:, None, None, : self.length]

    def __call__(self, ids: Any, cache: Any, position_ids: Any) -> tuple[Any, Any]:
        from .decoding import output_cache

        out = self.lm(inputs_embeds=self.embed(ids), attention_mask=self.next_mask(), position_ids=position_ids,
                      use_cache=True, **{self.kw: cache})
        return self.head(out.last_hidden_state[:, -1]), output_cache(out)


class StreamInputs(NamedTuple):
    """One more network (or view) decoded in lockstep: its model, prefills, prompt-prefix caches and the
    action permutation under which its words are read (``None``: the words as they are; the mirror view
    reads ``left`` as ``right``, :data:`.mirror.MIRROR_ACTIONS`)."""

    model: Any
    prefills: Sequence[dict[str, Any]]
    prefixes: Sequence[Any] | None = None
    perm: Sequence[int] | None = None


class DecodeStream:
    """One network's side of a batched single-token decode: its prefill, KV cache, padding mask and
    M-RoPE positions; :meth:`feed` appends the chosen words and returns the next log-probs (B, V).
    ``perm``: this stream's word for action ``a`` is the token of action ``perm[a]`` (:meth:`words`)."""

    def __init__(self, model: Any, prefills: list[dict[str, Any]], horizon: int, pad_token_id: int,
                 prefixes: Sequence[Any] | None = None, perm: Sequence[int] | None = None):
        import torch

        self.perm = None if perm is None else torch.tensor(list(perm), dtype=torch.long)

        from .decoding import _log_softmax, _rope_deltas, cache_kwarg, collate_prefills, output_cache

        self.model, self.kw = model, cache_kwarg(model)
        if prefixes is not None:
            from .prefix_cache import prefill_with_prefixes

            out, full_mask, lengths = prefill_with_prefixes(model, prefills, prefixes, pad_token_id, self.kw)
            padded = not bool(full_mask.all())
            batch = {"attention_mask": full_mask,
                     "position_ids": torch.stack([p["position_ids"].amax(dim=2)[:, 0] for p in prefills], dim=1)
                     .unsqueeze(2)}  # (3, B, 1): each sample's largest position, all _rope_deltas reads
        else:
            batch, lengths = collate_prefills(prefills, pad_token_id)
            padded = bool((lengths != lengths.max()).any())
            out = model(**batch, use_cache=True, logits_to_keep=1)
        self.b = b = int(lengths.shape[0])
        self.cache = output_cache(out)
        self.logp = _log_softmax(out.logits[:, -1])
        self.deltas = _rope_deltas(model, batch, lengths)
        # next position of each sample: its real length plus its M-RoPE delta (what the model's own
        # incremental path computes from the cache length, which padding would shift)
        pos = lengths.to(out.logits.device).view(b, 1)
        if self.deltas is not None:
            pos = pos + self.deltas.to(out.logits.device).view(-1, 1).expand(b, 1)
        self.pos = pos
        self.mask = batch["attention_mask"] if padded else None
        self.fast = TextDecodeStep(model, self.mask, horizon) if fast_step_supported(model) else None

    def words(self, ids: Any) -> Any:
        """This stream's token of each action (ACTIONS order) from the action words' ids."""
        return ids if self.perm is None else ids[self.perm.to(ids.device)]

    def feed(self, nxt: Any, i: int) -> Any:
        """Feed the words chosen at position ``i`` ((B, 1) ids); the log-probs of position i + 1."""
        import torch

        from .decoding import _log_softmax, output_cache

        b = self.b
        positions = None if self.deltas is None else (self.pos + i).view(1, b, 1).expand(3, b, 1)
        if self.fast is not None:  # the language model alone, masks ready-made (:mod:`.decode_step`)
            logits, self.cache = self.fast(nxt, self.cache, positions)
        else:
            step_kw: dict[str, Any] = {self.kw: self.cache}
            if positions is not None:
                step_kw["position_ids"] = positions
            if self.mask is not None:
                self.mask = torch.cat([self.mask, self.mask.new_ones((b, 1))], dim=1)
                step_kw["attention_mask"] = self.mask
            out = self.model(input_ids=nxt, use_cache=True, logits_to_keep=1, **step_kw)
            self.cache, logits = output_cache(out), out.logits[:, -1]
        self.logp = _log_softmax(logits)
        return self.logp


def mixture_scores(scores: Sequence[Any]) -> Any:
    """The ensemble's word scores at one position: the log of the mean of each network's q (Eq. 2) over the
    four words; one network's scores are returned as they are (so its plans are unchanged)."""
    import torch

    if len(scores) == 1:
        return scores[0]
    q = torch.stack([torch.softmax(sc.double(), dim=1) for sc in scores]).mean(dim=0)
    return torch.log(q).to(scores[0].dtype)

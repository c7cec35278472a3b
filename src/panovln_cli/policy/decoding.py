"""Greedy decoding of H action words, constrained to the action vocabulary, with q per position (Eq. 2).

At position i the policy scores each of the four action words — the *word*, not its first token:
``z_i(a) = Σ_k log p(t_k | O, â_<i, t_<k)`` over the word's tokens ``t_1..t_n`` (for a single-token
word this is its log-probability, i.e. its logit up to a constant shared by the four, so
``softmax`` over the four gives exactly Eq. 2's ``q``). The chosen word is ``argmax z_i`` (greedy,
and the model cannot stray outside the vocabulary); its tokens are appended and decoding goes on
for all H positions. ``u_i = -log q_i(â_i)`` feeds CGE.

Word tokens: the first word of the answer has no leading space, later words have one (the target
text is ``"w1 w2 … wH"``); :class:`ActionVocabulary` holds both tokenisations, and training builds
its labels from the same ids (:func:`.inputs.build_training_example`).
"""

from __future__ import annotations

import copy
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..actions import ACTIONS, action_uncertainty, normalise_over_actions
from .decode_step import DecodeStream, StreamInputs, mixture_scores
from .stop_rules import confirm_stop, gate_stop  # noqa: F401  (gate_stop: part of this module's API)


@dataclass(frozen=True)
class ActionVocabulary:
    """Token ids of each action word as the first answer word and as a later (space-led) word."""

    first: tuple[tuple[int, ...], ...]  # ACTIONS order
    later: tuple[tuple[int, ...], ...]

    @classmethod
    def from_tokenizer(cls, tokenizer: Any) -> ActionVocabulary:
        def ids(text: str) -> tuple[int, ...]:
            return tuple(tokenizer(text, add_special_tokens=False)["input_ids"])

        first = tuple(ids(w) for w in ACTIONS)
        later = tuple(ids(" " + w) for w in ACTIONS)
        for w, a, b in zip(ACTIONS, first, later):
            if not a or not b:
                raise ValueError(f"tokenizer encodes the action word {w!r} to nothing")
            joined = ids(f"{w} {w}")
            if joined != a + b:  # the answer must tokenise word by word
                raise ValueError(f"tokenizer splits '{w} {w}' as {joined}, not {a} + {b}")
        return cls(first, later)

    def candidates(self, position: int) -> tuple[tuple[int, ...], ...]:
        return self.first if position == 0 else self.later

    def word_ids(self, word: str, position: int) -> list[int]:
        return list(self.candidates(position)[ACTIONS.index(word)])

    @property
    def single_token(self) -> bool:
        return all(len(c) == 1 for c in self.first + self.later)


@dataclass
class DecodeResult:
    actions: list[str]
    q: np.ndarray  # (H, 4) Eq. 2, ACTIONS order
    scores: np.ndarray  # (H, 4) word log-probabilities z_i(a)
    timing: dict[str, float] = field(default_factory=dict)
    forwards: int = 0

    @property
    def ids(self) -> list[int]:
        return [ACTIONS.index(a) for a in self.actions]

    @property
    def uncertainty(self) -> np.ndarray:
        return action_uncertainty(self.q, self.ids)


def _log_softmax(logits) -> Any:
    import torch

    return torch.log_softmax(logits.float(), dim=-1)


_CACHE_KWARG: dict[type, str] = {}


def cache_kwarg(model) -> str:
    """The forward argument that takes the KV cache: ``cache`` since transformers 5.27 (which deprecates
    ``past_key_values``, removal announced for 5.40), ``past_key_values`` before."""
    cls = type(model)
    if cls not in _CACHE_KWARG:
        import inspect

        params = inspect.signature(model.forward).parameters
        _CACHE_KWARG[cls] = "cache" if "cache" in params else "past_key_values"
    return _CACHE_KWARG[cls]


def output_cache(out) -> Any:
    """The KV cache of a forward's output (``cache`` or, on older transformers, ``past_key_values``)."""
    c = getattr(out, "cache", None)
    return c if c is not None else getattr(out, "past_key_values", None)


def rope_positions(model: Any, input_ids, mm_token_type_ids, image_grid_thw, attention_mask):
    """The M-RoPE ``position_ids`` (3, 1, L) of one prompt, as the model's own prefill computes them
    (its ``get_rope_index``), so that a caller can compute them once per prompt layout and pass them
    with the prefill; ``None`` for a model without M-RoPE."""
    inner = getattr(model, "model", None)
    fn = getattr(inner, "get_rope_index", None)
    if fn is None or not hasattr(inner, "rope_deltas"):
        return None
    try:
        pos, _ = fn(input_ids, mm_token_type_ids=mm_token_type_ids, image_grid_thw=image_grid_thw,
                    attention_mask=attention_mask)
    except TypeError:  # another get_rope_index signature: leave the positions to the model's prefill
        return None
    return pos


def _rope_deltas(model: Any, batch: dict[str, Any], lengths) -> Any:
    """Each sample's M-RoPE delta (next position − real length) after the prefill: from the
    ``position_ids`` the prefill was given (``max + 1 − length``, what ``get_rope_index`` returns, which
    the model is then told as its ``rope_deltas``), else what the model computed itself."""
    inner = getattr(model, "model", None)
    pos = batch.get("position_ids")
    if pos is None:
        return getattr(inner, "rope_deltas", None)
    deltas = (pos.amax(dim=(0, 2)) + 1 - lengths.to(pos.device)).view(-1, 1)
    if inner is not None and hasattr(inner, "rope_deltas"):
        inner.rope_deltas = deltas  # the model's own incremental path (and generate) reads it
    return deltas


def _step(model, tokens: tuple[int, ...], cache, device) -> tuple[Any, Any]:
    """Feed ``tokens`` after ``cache``; returns (log-probs at every fed position (n, V), cache)."""
    import torch

    ids = torch.tensor([list(tokens)], dtype=torch.long, device=device)
    out = model(input_ids=ids, use_cache=True, **{cache_kwarg(model): cache})
    return _log_softmax(out.logits[0]), output_cache(out)


def greedy_decode(model: Any, prefill: dict[str, Any], vocab: ActionVocabulary, horizon: int,
                  min_stop_q: float = 0.0, first_stop_q: float | None = None) -> DecodeResult:
    """Prefill the prompt (``prefill`` = forward kwargs) and decode ``horizon`` action words greedily."""
    return greedy_decode_batch(model, [prefill], vocab, horizon, min_stop_q=min_stop_q,
                               first_stop_q=None if first_stop_q is None else [first_stop_q])[0]


def greedy_decode_batch(model: Any, prefills: Sequence[dict[str, Any]], vocab: ActionVocabulary, horizon: int,
                        pad_token_id: int = 0, prefixes: Sequence[Any] | None = None,
                        min_stop_q: float | Sequence[float] = 0.0,
                        first_stop_q: Sequence[float] | None = None,
                        members: Sequence[StreamInputs] = (),
                        ) -> list[DecodeResult]:
    """:func:`greedy_decode` of several prompts at once: one left-padded prefill and one forward per
    position for the whole batch (single-token action words; each sample gets the result it would get
    alone, within float tolerance). Multi-token words are decoded one sample at a time.

    ``prefixes``: per prompt, the cached keys/values of its text prefix (:mod:`.prefix_cache`), so only
    the rest is prefilled; used when every prompt has one (and the words are single tokens).

    ``min_stop_q`` > 0: a ``stop`` whose q is below it is replaced by the best other word (:func:`gate_stop`;
    0 = plain greedy, the paper); one value for all prompts or one per prompt. ``first_stop_q``: one value
    per prompt, the q of ``stop`` at the first position from which it is chosen (:func:`confirm_stop`;
    None = plain greedy). ``members``: other networks (``policy.ensemble``) or views (``policy.mirror_tta``)
    whose q is averaged with this model's at every position (:class:`.decode_step.StreamInputs`;
    single-token words only)."""
    if not prefills:
        return []
    if first_stop_q is not None:
        first_stop_q = [float(v) for v in first_stop_q]
        if len(first_stop_q) != len(prefills):
            raise ValueError(f"first_stop_q has {len(first_stop_q)} values for {len(prefills)} prompts")
    if not isinstance(min_stop_q, (int, float)):
        min_stop_q = [float(v) for v in min_stop_q]
        if len(min_stop_q) != len(prefills):
            raise ValueError(f"min_stop_q has {len(min_stop_q)} values for {len(prefills)} prompts")
    per = min_stop_q if isinstance(min_stop_q, list) else [min_stop_q] * len(prefills)
    members = [StreamInputs(m.model, list(m.prefills),
                            None if m.prefixes is None or any(x is None for x in m.prefixes) else m.prefixes, m.perm)
               for m in members]
    one_by_one = not vocab.single_token or (len(prefills) > 1 and not hasattr(getattr(model, "model", None),
                                                                              "rope_deltas"))
    if members and one_by_one:
        raise ValueError("an ensemble (policy.ensemble) needs action words of one token each and M-RoPE models")
    if one_by_one:
        firsts = first_stop_q or [None] * len(prefills)
        return [_greedy_decode_one(model, p, vocab, horizon, q, f) for p, q, f in zip(prefills, per, firsts)]
    if prefixes is not None and (len(prefixes) != len(prefills) or any(p is None for p in prefixes)):
        prefixes = None
    return _greedy_decode_single_token(model, list(prefills), vocab, horizon, pad_token_id, prefixes, min_stop_q,
                                       first_stop_q, members)


def collate_prefills(prefills: Sequence[dict[str, Any]], pad_token_id: int = 0) -> tuple[dict[str, Any], Any]:
    """Left-pad the prompts of ``prefills`` into one batch; returns (forward kwargs, real lengths (B,)).

    Images follow the batch order (sample 0's images, then sample 1's, …), which is the order in which
    the model scatters features into image pads and walks ``image_grid_thw`` for M-RoPE; position ids
    skip the pads (``get_rope_index`` reads ``attention_mask``), so every sample keeps its positions.
    Prefills that carry their own ``position_ids`` ((3, 1, L), :func:`rope_positions`) get them
    left-padded with 0 at the pads, the tensor the model would compute.
    """
    import torch

    if len(prefills) == 1:
        p = prefills[0]
        return dict(p), torch.tensor([p["input_ids"].shape[1]], dtype=torch.long)
    lens = [int(p["input_ids"].shape[1]) for p in prefills]
    n, b = max(lens), len(prefills)
    dev = prefills[0]["input_ids"].device
    ids = torch.full((b, n), int(pad_token_id), dtype=torch.long, device=dev)
    mask = torch.zeros((b, n), dtype=torch.long, device=dev)
    mm = torch.zeros((b, n), dtype=prefills[0]["mm_token_type_ids"].dtype, device=dev)
    for i, (p, m) in enumerate(zip(prefills, lens)):
        ids[i, n - m:] = p["input_ids"][0]
        mask[i, n - m:] = p["attention_mask"][0]
        mm[i, n - m:] = p["mm_token_type_ids"][0]
    out: dict[str, Any] = {"input_ids": ids, "attention_mask": mask, "mm_token_type_ids": mm}
    if all("position_ids" in p for p in prefills):  # precomputed M-RoPE positions: pads at 0, as the model sets them
        pos = torch.zeros((3, b, n), dtype=prefills[0]["position_ids"].dtype, device=dev)
        for i, (p, m) in enumerate(zip(prefills, lens)):
            pos[:, i, n - m:] = p["position_ids"][:, 0]
        out["position_ids"] = pos
    if all("image_grid_thw" in p for p in prefills):
        out["image_grid_thw"] = torch.cat([p["image_grid_thw"] for p in prefills], dim=0)
    if all("mm_encoder_outputs" in p for p in prefills):
        out["mm_encoder_outputs"] = _concat_encoder_outputs([p["mm_encoder_outputs"] for p in prefills])
    return out, torch.tensor(lens, dtype=torch.long)


def _concat_encoder_outputs(outputs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per-image features of several samples in batch order (``pooler_output`` tuples, deepstack layers)."""
    merged: dict[str, Any] = {}
    for key in outputs[0]:
        parts = [o[key] for o in outputs]
        pooled = tuple(t for p in parts for t in p.pooler_output)
        kw = {"pooler_output": pooled}
        deep = getattr(parts[0], "deepstack_features", None)
        if deep is not None:
            kw["deepstack_features"] = [tuple(t for p in parts for t in p.deepstack_features[k])
                                        for k in range(len(deep))]
        merged[key] = type(parts[0])(**kw)
    return merged


def _greedy_decode_single_token(model: Any, prefills: list[dict[str, Any]], vocab: ActionVocabulary,
                                horizon: int, pad_token_id: int, prefixes: Sequence[Any] | None = None,
                                min_stop_q: float | list[float] = 0.0,
                                first_stop_q: list[float] | None = None,
                                members: Sequence[StreamInputs] = ()) -> list[DecodeResult]:
    """All four words are one token: each position is one batched forward; scores, argmax and the next
    tokens stay tensors (no per-step Python over the batch). ``members``: other networks or views decoded in
    lockstep: each position's choice follows the mean of their q and this model's (:func:`mixture_scores`)
    and is fed to every stream, as its own word (:meth:`.decode_step.DecodeStream.words`)."""
    import torch

    t0 = time.perf_counter()
    with torch.inference_mode():
        streams = [DecodeStream(model, prefills, horizon, pad_token_id, prefixes)]
        streams += [DecodeStream(m.model, list(m.prefills), horizon, pad_token_id, m.prefixes, m.perm)
                    for m in members]
        b = streams[0].b
        device = streams[0].logp.device
        t1 = time.perf_counter()
        cand = [torch.tensor([c[0] for c in vocab.candidates(i)], dtype=torch.long, device=device)
                for i in range(min(horizon, 2))]
        rows, choices = [], []
        forwards = 1
        for i in range(horizon):
            ids_i = cand[min(i, 1)]
            scores = mixture_scores([s.logp.index_select(1, s.words(ids_i)) for s in streams])  # (B, 4)
            rows.append(scores)
            choice = gate_stop(scores, scores.argmax(dim=1), min_stop_q)
            if i == 0:
                choice = confirm_stop(scores, choice, first_stop_q)
            choices.append(choice)
            if i == horizon - 1:
                break
            for s in streams:
                s.feed(s.words(ids_i)[choice].view(b, 1), i)
            forwards += 1
    t2 = time.perf_counter()
    scores_all = torch.stack(rows, dim=1).double().cpu().numpy()  # (B, H, 4)
    chosen = torch.stack(choices, dim=1).cpu().numpy()  # (B, H)
    timing = {"prefill_s": t1 - t0, "decode_s": t2 - t1, "total_s": t2 - t0, "batch": b}
    results = []
    for k in range(b):
        sc = scores_all[k]
        acts = [ACTIONS[int(j)] for j in chosen[k]]
        results.append(DecodeResult(acts, normalise_over_actions(sc), sc, dict(timing), forwards))
    return results


def _greedy_decode_one(model: Any, prefill: dict[str, Any], vocab: ActionVocabulary, horizon: int,
                       min_stop_q: float = 0.0, first_stop_q: float | None = None) -> DecodeResult:
    """One prompt, any tokenisation of the words: a multi-token word is scored whole on a copy of the cache."""
    import torch

    t0 = time.perf_counter()
    device = prefill["input_ids"].device
    with torch.inference_mode():
        out = model(**prefill, use_cache=True, logits_to_keep=1)
        next_logp = _log_softmax(out.logits[0, -1])
        cache = output_cache(out)
        _rope_deltas(model, prefill, torch.tensor([prefill["input_ids"].shape[1]]))
        t1 = time.perf_counter()
        forwards = 1
        actions: list[str] = []
        scores = np.zeros((horizon, len(ACTIONS)), dtype=np.float64)
        for i in range(horizon):
            cands = vocab.candidates(i)
            states: dict[int, tuple[Any, Any]] = {}  # candidate -> (next log-probs, cache) after it
            for a, toks in enumerate(cands):
                s = float(next_logp[toks[0]])
                if len(toks) > 1:  # score the whole word on a copy of the state
                    lp, c = _step(model, toks, copy.deepcopy(cache), device)
                    forwards += 1
                    s += float(sum(lp[k, toks[k + 1]] for k in range(len(toks) - 1)))
                    states[a] = (lp[-1], c)
                scores[i, a] = s
            row = torch.from_numpy(scores[i:i + 1])
            choice = gate_stop(row, row.argmax(dim=1), min_stop_q)
            if i == 0 and first_stop_q is not None:
                choice = confirm_stop(row, choice, [first_stop_q])
            best = int(choice[0])
            actions.append(ACTIONS[best])
            if i == horizon - 1:
                break
            if best in states:
                next_logp, cache = states[best]
            else:
                lp, cache = _step(model, cands[best], cache, device)
                forwards += 1
                next_logp = lp[-1]
    t2 = time.perf_counter()
    q = normalise_over_actions(scores)
    return DecodeResult(actions, q, scores, {"prefill_s": t1 - t0, "decode_s": t2 - t1, "total_s": t2 - t0},
                        forwards)


def sequence_word_scores(model: Any, prefill: dict[str, Any], vocab: ActionVocabulary,
                         actions: list[str]) -> np.ndarray:
    """Reference scorer without a KV cache: z_i(a) for the given action prefix, one full forward per
    (position, word). Slow; used by tests to check :func:`greedy_decode`."""
    import torch

    base = prefill["input_ids"][0].tolist()
    out = np.zeros((len(actions), len(ACTIONS)))
    extra = {k: v for k, v in prefill.items()
             if k not in ("input_ids", "attention_mask", "mm_token_type_ids", "position_ids")}
    with torch.inference_mode():
        prefix: list[int] = []
        for i, chosen in enumerate(actions):
            for a, toks in enumerate(vocab.candidates(i)):
                seq = base + prefix + list(toks)
                ids = torch.tensor([seq], device=prefill["input_ids"].device)
                mm = torch.zeros_like(ids, dtype=torch.int32)
                mm[0, : len(base)] = prefill["mm_token_type_ids"][0]
                kw = dict(extra)
                if "mm_encoder_outputs" in kw:
                    kw["mm_encoder_outputs"] = dict(kw["mm_encoder_outputs"])
                logp = _log_softmax(model(input_ids=ids, attention_mask=torch.ones_like(ids),
                                          mm_token_type_ids=mm, **kw).logits[0])
                start = len(base) + len(prefix)
                out[i, a] = float(sum(logp[start - 1 + k, toks[k]] for k in range(len(toks))))
            prefix += list(vocab.candidates(i)[ACTIONS.index(chosen)])
    return out

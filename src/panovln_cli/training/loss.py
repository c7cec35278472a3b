"""Action-sequence supervision (Eq. 1) on the action tokens only.

    L_act = -(1/H) Σ_{i=1..H} log p(a*_i | O, a*_<i)

computed with teacher forcing: the input holds the whole target ``w1 … wH`` and the logits at
token ``j-1`` score token ``j``. Labels are -100 everywhere except the action tokens. When an
action word is several tokens, the log-probability of position ``i`` is the *sum* over its
tokens (the probability of the whole word). The loss of a sample is the mean over its H
positions; the batch loss is the mean over samples (samples without labels are left out).

``position_weights`` (optional, off in the paper presets) weights position ``i`` by ``w_i`` instead
(a weighted mean over the positions present): with teacher forcing, positions after the first can
mostly be predicted by copying the previous word, so the first action — the one that must come
from what the policy sees — carries 1/H of the signal; :func:`decay_weights` gives ``γ^i``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

IGNORE_INDEX = -100


@dataclass
class ActionLoss:
    loss: Any  # scalar tensor: mean over samples of the per-sample mean over positions
    per_sample: Any  # (B,) per-sample loss (0 where a sample had no labels)
    position_logp: Any  # (B, H) summed log-prob per action position (0 where absent)
    position_mask: Any  # (B, H) bool: position present
    valid: Any  # (B,) bool: sample had at least one labelled token
    correct: Any  # (B, H) bool: every token of the word was the argmax (teacher forcing)


def positions_single_token(labels):
    """Action position of every labelled token when each word is exactly one token."""
    import torch

    lab = labels != IGNORE_INDEX
    pos = torch.cumsum(lab.long(), dim=1) - 1
    return torch.where(lab, pos, torch.full_like(pos, -1))


def positions_from_word_starts(labels, word_start):
    """Action position of every labelled token given a mask of the first token of each word."""
    import torch

    lab = labels != IGNORE_INDEX
    starts = word_start.bool() & lab
    pos = torch.cumsum(starts.long(), dim=1) - 1
    return torch.where(lab & (pos >= 0), pos, torch.full_like(pos, -1))


def decay_weights(horizon: int, gamma: float) -> list[float]:
    """Position weights ``γ^i``, i = 0 … H-1 (γ = 1: Eq. 1's uniform mean)."""
    if not 0 < gamma <= 1:
        raise ValueError(f"position decay must be in (0, 1], got {gamma}")
    return [gamma ** i for i in range(int(horizon))]


def scored_columns(labels):
    """The sequence columns whose next-token logits score a label (1-D, sorted): the union over the
    batch of ``i`` with ``labels[:, i + 1]`` labelled. Passed as ``logits_to_keep`` so the LM head
    and its backward run on these columns only (the answer's ~H words instead of the whole prompt)."""
    return (labels[:, 1:] != IGNORE_INDEX).any(dim=0).nonzero().squeeze(1)


def action_sequence_loss(logits, labels, positions=None, horizon: int | None = None,
                         position_weights=None, aligned: bool = False) -> ActionLoss:
    """Eq. 1 from full-sequence ``logits`` (B, L, V) and ``labels`` (B, L).

    ``positions`` (B, L) gives the action index 0..H-1 of each labelled token (-1 elsewhere);
    default: every labelled token is its own position. ``horizon`` fixes H (default: the
    largest position present + 1). Log-softmax is taken in float32 and only at labelled rows.
    ``aligned=True``: ``logits[:, i]`` already scores ``labels[:, i]`` (logits kept only where they
    score a label, :func:`scored_columns`), so no next-token shift is applied.
    """
    import torch

    if logits.dim() != 3 or labels.shape != logits.shape[:2]:
        raise ValueError(f"logits {tuple(logits.shape)} and labels {tuple(labels.shape)} do not match")
    if positions is None:
        positions = positions_single_token(labels)
    if positions.shape != labels.shape:
        raise ValueError("positions must have the shape of labels")
    b = labels.shape[0]
    tgt = labels if aligned else labels[:, 1:]
    pos = positions if aligned else positions[:, 1:]
    sel = tgt != IGNORE_INDEX
    if (pos[sel] < 0).any():
        raise ValueError("a labelled token has no action position")
    h = int(horizon) if horizon is not None else (int(pos[sel].max()) + 1 if sel.any() else 1)
    if sel.any() and int(pos[sel].max()) >= h:
        raise ValueError(f"action position {int(pos[sel].max())} >= horizon {h}")
    rows = (logits if aligned else logits[:, :-1])[sel].float()  # (N, V): only the rows that score a label
    logp_all = torch.log_softmax(rows, dim=-1)
    tok = tgt[sel]
    tok_logp = logp_all.gather(1, tok.unsqueeze(1)).squeeze(1)
    tok_ok = logp_all.argmax(dim=-1) == tok
    bidx = torch.arange(b, device=labels.device).unsqueeze(1).expand_as(tgt)[sel]
    flat = bidx * h + pos[sel]
    position_logp = torch.zeros(b * h, dtype=tok_logp.dtype, device=tok_logp.device)
    position_logp = position_logp.index_add(0, flat, tok_logp).view(b, h)
    counts = torch.zeros(b * h, dtype=torch.long, device=labels.device).index_add(
        0, flat, torch.ones_like(flat)).view(b, h)
    wrong = torch.zeros(b * h, dtype=torch.long, device=labels.device).index_add(
        0, flat, (~tok_ok).long()).view(b, h)
    mask = counts > 0
    n_pos = mask.sum(dim=1)
    valid = n_pos > 0
    if position_weights is None:
        per_sample = -(position_logp.sum(dim=1)) / n_pos.clamp(min=1).to(position_logp.dtype)
    else:
        w = torch.as_tensor(position_weights, dtype=position_logp.dtype, device=position_logp.device)
        if w.shape != (h,):
            raise ValueError(f"position_weights has shape {tuple(w.shape)}, expected ({h},)")
        wm = w.unsqueeze(0) * mask.to(w.dtype)
        per_sample = -(position_logp * wm).sum(dim=1) / wm.sum(dim=1).clamp(min=1e-12)
    per_sample = torch.where(valid, per_sample, torch.zeros_like(per_sample))
    n_valid = valid.sum()
    if int(n_valid) == 0:
        loss = logits.sum() * 0.0  # keeps the graph (DDP needs every rank to backprop)
    else:
        loss = per_sample.sum() / n_valid.to(per_sample.dtype)
    return ActionLoss(loss=loss, per_sample=per_sample, position_logp=position_logp, position_mask=mask,
                      valid=valid, correct=mask & (wrong == 0))

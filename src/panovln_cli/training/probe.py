"""Does a trained policy use its inputs? The first action's sensitivity to each input, swapped.

:func:`input_sensitivity` scores a list of training items (``TrainDataset`` items) with teacher
forcing, then again with one input — the current image, its depth, the history frames or the
instruction — taken from another item (the list rotated by one), and reports how much the first
action's distribution over the four actions moves: the mean KL divergence and the share of items
whose most likely first action changes. An input whose swap moves nothing is ignored by the policy
(a near-chance navigator typically ignores its current view); the first action is the one that must
come from the inputs (later ones can be copied from the previous word under teacher forcing).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

INPUTS = ("current", "depth", "history", "instruction")


def first_action_logprobs(net: Any, collate: Any, items: Sequence[dict]) -> Any:
    """``(N, 4)`` log-probabilities of the first action (ACTIONS order; first token of each word)."""
    import torch

    batch = collate(list(items))
    with torch.no_grad():
        logits = net(batch).logits
    labels, pos = batch["labels"], batch["action_positions"]
    cand = torch.tensor([c[0] for c in collate.vocab.candidates(0)], device=logits.device)
    rows = []
    for i in range(len(items)):
        j = int(((labels[i] != -100) & (pos[i] == 0)).nonzero()[0, 0])
        rows.append(torch.log_softmax(logits[i, j - 1].float()[cand], dim=-1))
    return torch.stack(rows)


def input_sensitivity(net: Any, collate: Any, items: Sequence[dict], batch: int = 16) -> dict[str, dict]:
    """``{input: {"kl": mean KL(base || swapped), "changed": share of argmax changes}}`` per input present."""
    import torch

    items = list(items)
    if len(items) < 2:
        raise ValueError("input_sensitivity needs at least two items to swap inputs between")

    def score(its):
        return torch.cat([first_action_logprobs(net, collate, its[k:k + batch]) for k in range(0, len(its), batch)])

    base = score(items)
    out = {}
    rotated = items[1:] + items[:1]
    for key in INPUTS:
        if key not in items[0]:
            continue
        swapped = score([{**it, key: other[key]} for it, other in zip(items, rotated)])
        kl = (base.exp() * (base - swapped)).sum(-1)
        out[key] = {"kl": float(kl.mean()), "changed": float((base.argmax(-1) != swapped.argmax(-1)).float().mean())}
    return out

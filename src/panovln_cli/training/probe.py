"""Does a trained policy use its inputs? The first action's sensitivity to each input, swapped.

:func:`input_sensitivity` scores a list of training items (``TrainDataset`` items) with teacher
forcing, then again with one input — the current image, its depth, the history frames or the
instruction — taken from another item (the list rotated by one), and reports how much the first
action's distribution over the four actions moves: the mean KL divergence and the share of items
whose most likely first action changes. An input whose swap moves nothing is ignored by the policy
(a near-chance navigator typically ignores its current view); the first action is the one that must
come from the inputs (later ones can be copied from the previous word under teacher forcing).

:func:`depth_readout` says where a view the policy ignores gets lost: the held-out R² of a linear
readout of the depth around the agent from the current image's fused tokens and from the hidden state
that predicts the first action.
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


# --------------------------------------------------------------------------- where does the view get lost?
READOUT_SECTORS = 8  # azimuth sectors of the depth target (45° each)


def depth_sectors(depth: Any, sectors: int = READOUT_SECTORS, band: tuple[float, float] = (0.35, 0.65)) -> Any:
    """Mean ``log1p(range)`` of the ERP depth in ``sectors`` azimuth sectors of the band of rows around
    the horizon (fractions of the height): a low-dimensional summary of where the free space is."""
    import numpy as np

    d = np.log1p(np.asarray(depth, dtype=np.float64))
    if d.ndim != 2 or d.shape[1] % sectors:
        raise ValueError(f"depth of shape {d.shape} does not split into {sectors} azimuth sectors")
    h, w = d.shape
    rows = d[int(h * band[0]):max(int(h * band[0]) + 1, int(h * band[1]))]
    return rows.reshape(rows.shape[0], sectors, w // sectors).mean(axis=(0, 2))


def ridge_r2(x: Any, y: Any, train_fraction: float = 0.75, lam: float = 0.1) -> float:
    """Held-out R² of a ridge regression ``x → y`` (features standardised on the training part; the last
    ``1 - train_fraction`` of the rows are held out). ≤ 0: ``y`` is not linearly decodable from ``x``."""
    import numpy as np

    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    n = len(x)
    k = round(n * train_fraction)
    if k < 2 or n - k < 2:
        raise ValueError(f"ridge_r2 needs at least 2 training and 2 held-out rows, got {n} rows")
    mu, sd = x[:k].mean(0), x[:k].std(0) + 1e-6
    xs = np.concatenate([(x - mu) / sd, np.ones((n, 1))], axis=1)
    a = xs[:k].T @ xs[:k] + lam * k * np.eye(xs.shape[1])
    w = np.linalg.solve(a, xs[:k].T @ y[:k])
    resid = ((xs[k:] @ w - y[k:]) ** 2).sum()
    total = ((y[k:] - y[:k].mean(0)) ** 2).sum()
    return float(1.0 - resid / max(total, 1e-12))


def depth_readout(net: Any, collate: Any, items: Sequence[dict], batch: int = 16) -> dict[str, float]:
    """How far the current view's depth travels through the network (items need ``depth``).

    Held-out R² of the depth sectors (:func:`depth_sectors`) decoded linearly from: the current image's
    merged tokens after geometry fusion (``current_tokens``, what the language model receives), and the
    hidden state at the position that predicts the first action after the first layer and at the last
    (``answer_layer1``, ``answer_final``). Information present in the tokens but absent at the answer
    position is lost in the language model's attention, not in the vision path.
    """
    import numpy as np
    import torch

    items = [it for it in items if it.get("depth") is not None]
    if len(items) < 8:
        raise ValueError("depth_readout needs at least 8 items with depth")
    tokens, first, last = [], [], []
    with torch.no_grad():
        for k in range(0, len(items), batch):
            b = collate(items[k:k + batch])
            feats = net.encode_batch(b["pixel_values"], b["image_grid_thw"])
            grids = None
            if net.uses_geometry and b.get("geometry_input") is not None:
                grids = net.geometry_grids(b["geometry_input"])
            feats = net.fuse_current(feats, b["current_image_index"], grids, b["current_layout"])
            tokens.extend(feats[i].merged.flatten().float().cpu().numpy() for i in b["current_image_index"])
            out = net.vlm(input_ids=b["input_ids"], attention_mask=b["attention_mask"],
                          mm_token_type_ids=b["mm_token_type_ids"], image_grid_thw=b["image_grid_thw"],
                          mm_encoder_outputs=net.backbone.encoder_outputs(feats), output_hidden_states=True)
            labels, pos = b["labels"], b["action_positions"]
            j = ((labels != -100) & (pos == 0)).float().argmax(-1) - 1  # the position that predicts action 1
            rows = torch.arange(len(j))
            first.extend(out.hidden_states[1][rows, j].float().cpu().numpy())
            last.extend(out.hidden_states[-1][rows, j].float().cpu().numpy())
    y = np.stack([depth_sectors(it["depth"]) for it in items])
    return {"current_tokens": ridge_r2(np.stack(tokens), y), "answer_layer1": ridge_r2(np.stack(first), y),
            "answer_final": ridge_r2(np.stack(last), y)}

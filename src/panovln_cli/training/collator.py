"""Batches through the policy's own training-input builder (``policy/inputs.py``).

The collator never builds prompts itself: each item goes through
``build_training_example`` (chat prompt + images + target ``"w1 … wH"``, labels -100 except the
action tokens) and ``collate_training`` (right padding). It adds ``action_positions`` (B, L): the
action index 0..H-1 of every labelled token (from the per-word token ids of the action
vocabulary), which Eq. 1 needs when a word is several tokens.

The collator holds only the processor/tokenizer (not the model), so DataLoader workers stay light.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .loss import IGNORE_INDEX

AUX_LABELS = ("progress", "goal_room")  # per-item labels of the auxiliary losses (float, NaN where absent)


@dataclass
class _ConfigView:
    image_token_id: int


class ProcessorView:
    """The parts of a ``Backbone`` that input building uses (processor, tokenizer, token ids)."""

    def __init__(self, backbone: Any):
        self.processor = backbone.processor
        self.tokenizer = backbone.tokenizer
        self.image_processor = backbone.image_processor
        self.config = _ConfigView(int(backbone.config.image_token_id))
        self.spec = getattr(backbone, "spec", None)


def action_positions(labels: Any, targets: Sequence[Sequence[str]], vocab: Any) -> Any:
    """(B, L) positions of the labelled tokens, -1 elsewhere, from each word's token count."""
    import torch

    pos = torch.full_like(labels, -1)
    for b, words in enumerate(targets):
        per_token = [i for i, w in enumerate(words) for _ in vocab.word_ids(w, i)]
        idx = (labels[b] != IGNORE_INDEX).nonzero(as_tuple=True)[0]
        if len(idx) != len(per_token):
            raise ValueError(f"sample {b}: {len(idx)} labelled tokens but the target has {len(per_token)}")
        pos[b, idx] = torch.tensor(per_token, dtype=labels.dtype)
    return pos


class Collator:
    def __init__(self, backbone: Any, policy_cfg: Any, *, geometry: bool = False):
        from ..policy.decoding import ActionVocabulary

        self.view = ProcessorView(backbone)
        self.cfg = policy_cfg
        self.geometry_cfg = policy_cfg.geometry if geometry else None
        self.vocab = ActionVocabulary.from_tokenizer(backbone.tokenizer)
        tok = backbone.tokenizer
        self.pad_id = tok.pad_token_id if tok.pad_token_id is not None else tok.eos_token_id

    def example(self, item: dict[str, Any]) -> dict[str, Any]:
        from ..policy.inputs import build_training_example

        return build_training_example(self.view, self.cfg, item["instruction"], item["current"], item["history"],
                                      item["target"], vocab=self.vocab, geometry_cfg=self.geometry_cfg,
                                      depth=item.get("depth"))

    def __call__(self, items: Sequence[dict[str, Any]]) -> dict[str, Any]:
        from ..policy.inputs import collate_training

        batch = collate_training([self.example(it) for it in items], self.pad_id)
        batch["action_positions"] = action_positions(batch["labels"], [it["target"] for it in items], self.vocab)
        batch["horizon"] = int(self.cfg.horizon)
        for key in AUX_LABELS:  # NaN where an item has no such label
            if any(key in it for it in items):
                import torch

                batch[key] = torch.tensor([float(it.get(key, float("nan"))) for it in items])
        return batch

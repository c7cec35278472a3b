"""Left-right mirror augmentation of the training data (``train.mirror_augment``).

The mirror image of a training state is a state of the mirrored house: its panoramas (current,
history, range) flipped about the heading column and its instruction's ``left``/``right`` swapped
(:mod:`..policy.mirror`, the same transform as ``policy.mirror_tta``), and its expert target is the
original one with ``left`` and ``right`` exchanged. :class:`MirrorAugmented` holds the dataset and its
mirror: index ``i < n`` is item ``i``, ``n + i`` its mirror image, so every epoch (a seeded permutation
of all ``2n`` indices) holds both and resuming replays the same batches. The auxiliary labels (route
progress, goal room) are unchanged by a mirror. ``benchmarks/probe_mirror.py`` is why: the shipped
navigator loses 12 SR points on the mirror image of val_dev although its instructions name both sides
equally often.
"""

from __future__ import annotations

from typing import Any

from ..actions import ACTIONS
from ..errors import ConfigError
from ..policy.mirror import MIRROR_ACTIONS, mirror_image, mirror_instruction

MIRROR_WORDS = {w: ACTIONS[MIRROR_ACTIONS[i]] for i, w in enumerate(ACTIONS)}


def check_mirror_augment(cfg: Any) -> None:
    """Refuse (exit 2) what mirror augmentation does not combine with, before any data is prepared."""
    t = cfg.train
    if t.mirror_augment and t.curriculum_steps > 0:
        raise ConfigError("train.mirror_augment and train.curriculum_steps do not combine: the curriculum draws "
                          "its batches from the unmirrored states only", where="train.mirror_augment",
                          fix="set train.curriculum_steps=0 or train.mirror_augment=false")


def mirror_item(item: dict[str, Any]) -> dict[str, Any]:
    """The mirror image of one dataset item (a new dict; the item itself is left as it is)."""
    out = dict(item)
    out["instruction"] = mirror_instruction(item["instruction"])
    out["current"] = mirror_image(item["current"])
    out["history"] = [mirror_image(f) for f in item["history"]]
    if item.get("depth") is not None:
        out["depth"] = mirror_image(item["depth"])
    out["target"] = [MIRROR_WORDS[w] for w in item["target"]]
    return out


class MirrorAugmented:
    """A dataset of ``2n`` items: the ``n`` of ``dataset``, then their mirror images in the same order."""

    def __init__(self, dataset: Any):
        self.dataset = dataset
        self.n = len(dataset)

    def __len__(self) -> int:
        return 2 * self.n

    def __getitem__(self, index: int) -> dict[str, Any]:
        if not 0 <= index < 2 * self.n:
            raise IndexError(f"index {index} out of range for {2 * self.n} items")
        return self.dataset[index] if index < self.n else mirror_item(self.dataset[index - self.n])

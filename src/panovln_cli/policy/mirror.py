"""Left–right mirror test-time augmentation (``policy.mirror_tta``).

A panorama flipped about its heading column is the same place seen in a mirror: ERP column ``c`` holds
longitude ``((c + 0.5)/W − 0.5)·2π`` (ahead at the middle), so ``c → W − 1 − c`` negates every
longitude — left becomes right, ahead and behind stay. With the history frames and the range
panorama flipped alike and the instruction's ``left``/``right`` swapped, the mirrored call asks the
policy for the mirror image of the route, whose action words are the original ones with ``left`` and
``right`` exchanged (:data:`MIRROR_ACTIONS`). Decoding both calls in lockstep and averaging their q
(:mod:`.ensemble`'s mixture) is the flip augmentation of image models, made exact for navigation.
An evaluation-time lever, off in the paper presets. Instructions whose ``right`` means "correct" or
"just" are mirrored too, a known limit of the word swap.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..actions import LEFT, RIGHT

MIRROR_ACTIONS = tuple(RIGHT if a == LEFT else LEFT if a == RIGHT else a for a in range(4))  # ACTIONS order
MIRROR_SUFFIX = "~mirror"  # the mirrored call's episode key: its own history and prompt caches
_SIDES = re.compile(r"\b(left|right)\b", re.IGNORECASE)


def mirror_instruction(text: str) -> str:
    """``left`` ↔ ``right`` (whole words, the capitalisation kept)."""

    def swap(m: re.Match) -> str:
        w = m.group(0)
        other = "right" if w.lower() == "left" else "left"
        return other.upper() if w.isupper() else other.capitalize() if w[0].isupper() else other

    return _SIDES.sub(swap, text)


def mirror_image(img: np.ndarray | None) -> np.ndarray | None:
    """An ERP (RGB or range) flipped about its heading column."""
    return None if img is None else np.ascontiguousarray(img[:, ::-1])


def mirror_key(episode: Any) -> str:
    from .history_cache import episode_key

    key = episode_key(episode)
    return (key or "") + MIRROR_SUFFIX


@dataclass
class MirroredHistory:
    """A FrameHistory whose frames are the mirror images of another's (flipped when asked for)."""

    history: Any

    def __len__(self) -> int:
        return len(self.history)

    def frame(self, index: int) -> np.ndarray:
        return mirror_image(self.history.frame(index))


def mirror_input(inp: Any) -> Any:
    """The mirrored call of a PolicyInput (its own episode key, no simulator state)."""
    return replace(inp, instruction=mirror_instruction(inp.instruction), observation=mirror_image(inp.observation),
                   history=MirroredHistory(inp.history), depth=mirror_image(inp.depth),
                   episode_id=mirror_key(inp.episode_id), state=None)

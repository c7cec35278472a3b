"""The action vocabulary (VLN-CE ids, DESIGN §3), robust parsing of model output, and the per-action
uncertainty (Eq. 2) that the policies report and the execution strategies (``cge.py``) consume."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

STOP, FORWARD, LEFT, RIGHT = 0, 1, 2, 3
ACTIONS: tuple[str, ...] = ("stop", "forward", "left", "right")  # index == VLN-CE action id
ACTION_IDS: dict[str, int] = {w: i for i, w in enumerate(ACTIONS)}
FORWARD_STEP_M = 0.25  # Appendix A: forward 25 cm
TURN_ANGLE_DEG = 15.0  # Appendix A: left/right 15°

# common aliases emitted by VLMs / other toolkits, mapped to our words
_ALIASES = {
    "move_forward": "forward", "moveforward": "forward", "ahead": "forward", "straight": "forward",
    "↑": "forward", "turn_left": "left", "turnleft": "left", "←": "left",
    "turn_right": "right", "turnright": "right", "→": "right", "halt": "stop", "end": "stop",
    "done": "stop", "stay": "stop",
}
_TOKEN = re.compile(r"[a-z_]+|[↑←→]")


def action_id(word: str) -> int:
    try:
        return ACTION_IDS[word]
    except KeyError:
        raise ValueError(f"unknown action word {word!r}; expected one of {', '.join(ACTIONS)}") from None


def action_word(aid: int) -> str:
    if not 0 <= int(aid) < len(ACTIONS):
        raise ValueError(f"unknown action id {aid}; expected 0..{len(ACTIONS) - 1}")
    return ACTIONS[int(aid)]


@dataclass(frozen=True)
class ParsedActions:
    """Result of :func:`parse_actions`: exactly H words plus what had to be repaired."""

    actions: tuple[str, ...]
    repairs: tuple[str, ...] = field(default=())

    @property
    def repaired(self) -> bool:
        return bool(self.repairs)

    @property
    def ids(self) -> list[int]:
        return [ACTION_IDS[a] for a in self.actions]


def parse_actions(text: str, horizon: int) -> ParsedActions:
    """Parse an H-word model output into exactly ``horizon`` actions.

    Repair rules (each recorded in ``repairs``):
      * words are lower-cased; known aliases (``turn_left``, ``move_forward``, arrows …) are mapped;
      * any other word is dropped (``unknown word 'x'``);
      * everything after the first ``stop`` becomes ``stop`` (the episode ends there);
      * more than H words are truncated; fewer are padded with ``stop``;
      * no valid word at all gives H × ``stop`` (safe for a robot).
    """
    if horizon < 1:
        raise ValueError("horizon must be >= 1")
    repairs: list[str] = []
    words: list[str] = []
    for tok in _TOKEN.findall(text.lower()):
        w = _ALIASES.get(tok, tok)
        if w in ACTION_IDS:
            if w != tok:
                repairs.append(f"alias {tok!r} -> {w!r}")
            words.append(w)
        else:
            repairs.append(f"unknown word {tok!r} dropped")
    if not words:
        repairs.append("no valid action; all stop")
    if "stop" in words:
        first = words.index("stop")
        if any(w != "stop" for w in words[first + 1 : horizon]):
            repairs.append(f"actions after stop at position {first + 1} replaced by stop")
        words = words[: first + 1] + ["stop"] * max(0, len(words) - first - 1)
    if len(words) > horizon:
        repairs.append(f"{len(words)} words truncated to {horizon}")
        words = words[:horizon]
    elif len(words) < horizon:
        if words:
            repairs.append(f"{len(words)} words padded with stop to {horizon}")
        words = words + ["stop"] * (horizon - len(words))
    return ParsedActions(tuple(words), tuple(repairs))


def pad_with_stop(ids: list[int], horizon: int) -> list[int]:
    """The next-H expert target: truncate or pad with ``stop`` beyond the trajectory end (§3.2)."""
    out = list(ids[:horizon])
    return out + [STOP] * (horizon - len(out))


def normalise_over_actions(logits: np.ndarray) -> np.ndarray:
    """Softmax over the last axis (the 4 actions), numerically stable: q in Eq. 2."""
    z = np.asarray(logits, dtype=np.float64)
    z = z - z.max(axis=-1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=-1, keepdims=True)


def action_uncertainty(q: np.ndarray, chosen: Sequence[int]) -> np.ndarray:
    """``u_i = -log q_i(â_i)`` for normalised distributions ``q`` (H×4) and chosen ids (H)."""
    q = np.asarray(q, dtype=np.float64)
    idx = np.asarray(chosen, dtype=np.int64)
    if q.ndim != 2 or q.shape[1] != len(ACTIONS) or q.shape[0] != idx.shape[0]:
        raise ValueError(f"q must be H×{len(ACTIONS)} and chosen length H; got {q.shape}, {idx.shape}")
    p = q[np.arange(len(idx)), idx]
    with np.errstate(divide="ignore"):
        return -np.log(np.clip(p, 0.0, 1.0))

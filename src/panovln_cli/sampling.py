"""Training-state selection over an expert action sequence (§3.3 "Training sample selection").

A trajectory with actions ``a_0 … a_{T-1}`` (VLN-CE ids, the last one ``stop``) has states
``0 … T-1``: state ``t`` is the agent before executing ``a_t``; its target is the next H expert
actions ``a_t … a_{t+H-1}`` padded with ``stop`` (:func:`expert_target`). If a sequence does not
end with ``stop`` one is appended (the episode ends where the expert stops).

Two strategies return sorted, de-duplicated state indices:

* ``random`` – ``n`` distinct states drawn uniformly, seeded per (seed, episode key); the
  "random-start" sampling of the horizon ablation.
* ``decision`` – the paper's scheme: a stride-``s`` grid (``s = 6`` for H = 18, adjacent targets
  then overlap in 12 instead of 17 actions) plus the onset of every sustained turn (a run of at
  least ``turn_min_actions`` identical turn actions) plus the states near termination (the stop
  state and the ``termination_window`` states before it).

Everything here is pure Python over lists of ints; build-data and training share it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from .actions import LEFT, RIGHT, STOP, pad_with_stop

STRATEGIES = ("decision", "random")


def normalise_actions(actions: Sequence[int]) -> list[int]:
    """The sequence as ints, ending with exactly one trailing ``stop`` (appended if missing)."""
    out = [int(a) for a in actions]
    if not out or out[-1] != STOP:
        out.append(STOP)
    return out


def grid_states(num_states: int, stride: int) -> list[int]:
    """States ``0, s, 2s, …`` below ``num_states``."""
    if stride < 1:
        raise ValueError("stride must be >= 1")
    return list(range(0, max(0, num_states), stride))


def turn_onset_states(actions: Sequence[int], min_run: int = 2) -> list[int]:
    """First state of every run of >= ``min_run`` identical turns (left…left or right…right)."""
    if min_run < 1:
        raise ValueError("min_run must be >= 1")
    acts = [int(a) for a in actions]
    onsets: list[int] = []
    t = 0
    while t < len(acts):
        a = acts[t]
        if a in (LEFT, RIGHT):
            end = t
            while end + 1 < len(acts) and acts[end + 1] == a:
                end += 1
            if end - t + 1 >= min_run:
                onsets.append(t)
            t = end + 1
        else:
            t += 1
    return onsets


def termination_states(num_states: int, window: int) -> list[int]:
    """The stop state ``T-1`` and the ``window`` states before it."""
    if window < 0:
        raise ValueError("window must be >= 0")
    if num_states <= 0:
        return []
    return list(range(max(0, num_states - 1 - window), num_states))


def decision_states(actions: Sequence[int], *, stride: int = 6, turn_min_actions: int = 2,
                    termination_window: int = 3) -> list[int]:
    """The paper's decision-centric selection: grid ∪ sustained-turn onsets ∪ near termination."""
    acts = normalise_actions(actions)
    n = len(acts)
    chosen = set(grid_states(n, stride))
    chosen.update(turn_onset_states(acts, turn_min_actions))
    chosen.update(termination_states(n, termination_window))
    return sorted(chosen)


def stable_seed(seed: int, key: Any) -> list[int]:
    """A seed sequence for numpy from (seed, key) that does not depend on PYTHONHASHSEED."""
    digest = hashlib.blake2b(str(key).encode("utf-8"), digest_size=8).digest()
    return [int(seed) & 0xFFFFFFFF, int.from_bytes(digest, "little") & 0xFFFFFFFF,
            int.from_bytes(digest, "little") >> 32]


def random_states(num_states: int, n: int, *, seed: int = 0, key: Any = "") -> list[int]:
    """``min(n, num_states)`` distinct states drawn uniformly; same (seed, key) -> same states."""
    if n < 1:
        raise ValueError("n must be >= 1")
    if num_states <= 0:
        return []
    rng = np.random.default_rng(stable_seed(seed, key))
    pick = rng.choice(num_states, size=min(n, num_states), replace=False)
    return sorted(int(i) for i in pick)


def select_states(actions: Sequence[int], strategy: str = "decision", *, stride: int = 6,
                  turn_min_actions: int = 2, termination_window: int = 3, random_n: int = 4,
                  seed: int = 0, key: Any = "") -> list[int]:
    """State indices of one trajectory under ``strategy`` ("decision" or "random")."""
    if strategy == "decision":
        return decision_states(actions, stride=stride, turn_min_actions=turn_min_actions,
                               termination_window=termination_window)
    if strategy == "random":
        return random_states(len(normalise_actions(actions)), random_n, seed=seed, key=key)
    raise ValueError(f"unknown sampling strategy {strategy!r}; expected one of {', '.join(STRATEGIES)}")


def select_states_from_config(actions: Sequence[int], data_cfg: Any, *, key: Any = "") -> list[int]:
    """:func:`select_states` with the ``data`` config section's fields."""
    return select_states(actions, data_cfg.sampling, stride=data_cfg.stride,
                         turn_min_actions=data_cfg.turn_min_actions,
                         termination_window=data_cfg.termination_window,
                         random_n=data_cfg.random_samples_per_episode, seed=data_cfg.seed, key=key)


def expert_target(actions: Sequence[int], t: int, horizon: int) -> list[int]:
    """The next ``horizon`` expert actions from state ``t``, padded with ``stop`` (§3.2)."""
    acts = normalise_actions(actions)
    if not 0 <= t < len(acts):
        raise IndexError(f"state {t} outside 0..{len(acts) - 1}")
    return pad_with_stop(acts[t:], horizon)


def target_overlap(stride: int, horizon: int) -> int:
    """Actions shared by the targets of two adjacent grid states (17 -> 12 for H=18, s=6)."""
    return max(0, horizon - stride)

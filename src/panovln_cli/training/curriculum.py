"""Curriculum by route length: the first optimizer steps draw their batches from the shortest routes.

Competence-based curriculum (Platanios et al., 2019, "Competence-based curriculum learning for neural
machine translation"): at optimizer step ``t`` of the first ``T`` steps the learner may see the easiest
fraction ``c(t) = min(1, sqrt(t (1 − c0²) / T + c0²))`` of the samples, ``c0`` = the starting fraction.
A sample's difficulty is the number of actions of its episode's trajectory (longer routes have more
rooms and more sub-instructions). During the curriculum each batch is drawn uniformly with replacement
from the eligible samples, seeded by (seed, step, micro-batch, rank), so a resumed run draws the same
batches; after ``T`` the trainer's ordinary epochs take over. Off by default and in the paper presets.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any


def competence(step: int, steps: int, start: float) -> float:
    """Fraction of the samples (easiest first) open to optimizer step ``step`` (0-based) of ``steps``."""
    if steps <= 0 or step >= steps:
        return 1.0
    c0 = min(max(float(start), 0.0), 1.0)
    return min(1.0, math.sqrt(step * (1.0 - c0 * c0) / steps + c0 * c0))


def route_key(sample: Any) -> tuple[str, str]:
    """(scene, episode) of the route a sample belongs to: a recovery or DAgger roll-out
    (``ID@recoveryK``) counts as its source episode's route."""
    return sample.scene_id, str(sample.episode_id).split("@", 1)[0]


def route_difficulty(samples: Sequence[Any], lengths: Mapping[tuple[str, str], int]) -> list[int]:
    """Each sample's difficulty: the action count of its route's expert trajectory."""
    missing = {route_key(s) for s in samples} - set(lengths)
    if missing:
        key = sorted(missing)[0]
        raise ValueError(f"no trajectory length for {len(missing)} sample routes, e.g. scene {key[0]!r} "
                         f"episode {key[1]!r}")
    return [int(lengths[route_key(s)]) for s in samples]


class Curriculum:
    """Batch indices for the curriculum's steps; ``difficulty[i]`` is sample ``i``'s difficulty."""

    def __init__(self, difficulty: Sequence[float], steps: int, start: float, seed: int):
        if steps < 1:
            raise ValueError("a curriculum needs at least one step")
        self.difficulty = list(difficulty)
        # ties broken by index, so the ranking is deterministic
        self.order = sorted(range(len(difficulty)), key=lambda i: (difficulty[i], i))
        self.steps, self.start, self.seed = int(steps), float(start), int(seed)

    def eligible(self, step: int, batch: int) -> int:
        """Number of easiest samples open at ``step`` (at least one batch's worth)."""
        n = len(self.order)
        return min(n, max(batch, math.ceil(competence(step, self.steps, self.start) * n)))

    def batch(self, step: int, micro: int, size: int, rank: int = 0) -> list[int]:
        """Micro-batch ``micro`` of optimizer step ``step`` on ``rank``: ``size`` draws among the eligible."""
        import torch

        g = torch.Generator()
        g.manual_seed(((self.seed * 1_000_003 + step) * 131 + micro) * 8191 + rank)
        pool = self.eligible(step, size)
        picks = torch.randint(pool, (size,), generator=g).tolist()
        return [self.order[p] for p in picks]

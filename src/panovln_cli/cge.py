"""Execution strategies: confidence-guided execution (Eq. 2–3), fixed-k and random 1..H.

Eq. 2: ``q_i(a) = softmax over the 4 actions``; ``u_i = -log q_i(â_i)``.
Eq. 3: ``E = max{k ∈ 1..H : k ≤ E_min or U(k) ≤ B}`` with ``U(k) = Σ_{i≤k} u_i``.
Execution of the chosen prefix additionally stops at (and including) a predicted ``stop``.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .config.sections.cge import CGE_BUDGET, CGE_MIN_EXECUTION, CgeConfig

# U(k) is a float cumulative sum; values within this tolerance of B count as "equal to B".
BUDGET_TOLERANCE = 1e-9


def cge_length(uncertainty: Sequence[float], budget: float = CGE_BUDGET,
               min_execution: int = CGE_MIN_EXECUTION) -> int:
    """Eq. 3: the largest k in 1..H with k ≤ E_min or U(k) ≤ B."""
    u = np.asarray(uncertainty, dtype=np.float64)
    h = len(u)
    if h == 0:
        raise ValueError("empty plan")
    if np.any(u < 0) or np.any(np.isnan(u)):
        raise ValueError("uncertainties must be non-negative numbers")
    cum = np.cumsum(u)
    ok = cum <= budget + BUDGET_TOLERANCE
    best = min(min_execution, h)
    within = np.nonzero(ok)[0]
    if within.size:
        best = max(best, int(within[-1]) + 1)  # U is non-decreasing, so the last k within B
    return best


def truncate_at_stop(actions: Sequence[str], length: int) -> int:
    """Number of actions executed from a prefix of ``length``: a predicted stop ends it (inclusive)."""
    for i, a in enumerate(actions[:length]):
        if a == "stop":
            return i + 1
    return min(length, len(actions))


class ExecutionStrategy(Protocol):
    name: str

    def select(self, uncertainty: Sequence[float], *, key: tuple = ()) -> int:
        """Prefix length E in 1..H for one plan (before the stop truncation)."""
        ...


@dataclass(frozen=True)
class CGE:
    budget: float = CGE_BUDGET
    min_execution: int = CGE_MIN_EXECUTION
    name: str = "cge"

    def select(self, uncertainty: Sequence[float], *, key: tuple = ()) -> int:
        return cge_length(uncertainty, self.budget, self.min_execution)


@dataclass(frozen=True)
class FixedK:
    k: int
    name: str = "fixed"

    def select(self, uncertainty: Sequence[float], *, key: tuple = ()) -> int:
        return max(1, min(self.k, len(uncertainty)))


@dataclass(frozen=True)
class RandomK:
    """Uniform in [lo, min(hi, H)]; seeded per (seed, key) so sharded / resumed runs agree."""

    lo: int = 1
    hi: int | None = None
    seed: int = 0
    name: str = "random"

    def select(self, uncertainty: Sequence[float], *, key: tuple = ()) -> int:
        h = len(uncertainty)
        hi = min(self.hi or h, h)
        lo = min(self.lo, hi)
        words = [self.seed & 0xFFFFFFFF] + [zlib.crc32(str(k).encode()) for k in key]
        rng = np.random.default_rng(words)
        return int(rng.integers(lo, hi + 1))


def make_strategy(cfg: CgeConfig) -> ExecutionStrategy:
    if cfg.strategy == "cge":
        return CGE(cfg.budget, cfg.min_execution)
    if cfg.strategy == "fixed":
        return FixedK(cfg.fixed_k)
    return RandomK(cfg.random_min, cfg.random_max, cfg.seed)


def describe(strategy: ExecutionStrategy) -> str:
    if isinstance(strategy, CGE):
        return f"CGE (B={strategy.budget:g}, E_min={strategy.min_execution})"
    if isinstance(strategy, FixedK):
        return f"Fixed: {strategy.k} action{'s' if strategy.k != 1 else ''}"
    if isinstance(strategy, RandomK):
        return f"Random: {strategy.lo}–{strategy.hi or 'H'} actions"
    return strategy.name

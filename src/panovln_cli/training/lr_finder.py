"""Learning-rate range test (Smith, 2017): sweep the LR up exponentially over a few hundred updates
and read off where the loss falls fastest and where it blows up.

Every optimizer group keeps its ratio to the others (the paper's 1:10 vision:language ratio), so
the sweep is over one scale, reported as the language-model LR. The loss is smoothed with a
bias-corrected EMA; the sweep stops early once it exceeds ``diverge`` × its minimum.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any


@dataclass
class LRSweep:
    lrs: list[float] = field(default_factory=list)        # reference-group LR at each update
    losses: list[float] = field(default_factory=list)     # raw loss
    smoothed: list[float] = field(default_factory=list)   # bias-corrected EMA
    diverged_at: float | None = None

    def best(self) -> tuple[float, float]:
        """(LR, smoothed loss) at the minimum of the smoothed curve."""
        i = min(range(len(self.smoothed)), key=self.smoothed.__getitem__)
        return self.lrs[i], self.smoothed[i]

    def steepest(self, skip: int = 10) -> float:
        """LR where the smoothed loss falls fastest per decade of LR (after ``skip`` warm-up points,
        before the minimum)."""
        end = min(range(len(self.smoothed)), key=self.smoothed.__getitem__)
        lo = min(skip, max(0, end - 2))
        best_i, best_g = lo, math.inf
        for i in range(lo + 1, end + 1):
            g = (self.smoothed[i] - self.smoothed[i - 1]) / (math.log10(self.lrs[i]) - math.log10(self.lrs[i - 1]))
            if g < best_g:
                best_i, best_g = i, g
        return self.lrs[best_i]

    def suggestion(self) -> float:
        """A peak LR for a cosine schedule: the steepest-descent LR, at most a tenth of the minimum's."""
        return min(self.steepest(), self.best()[0] / 10.0)


def lr_sweep(optimizer: Any, step_fn: Callable[[Any], float], batches: Iterator[Any], *, min_lr: float,
             max_lr: float, steps: int, reference_group: int = 0, beta: float = 0.9,
             diverge: float = 4.0, progress: Callable[[int, int, float, float], None] | None = None) -> LRSweep:
    """Run ``steps`` updates with the reference group's LR going from ``min_lr`` to ``max_lr``.

    ``step_fn(batch)`` does forward, backward and ``optimizer.step()`` and returns the loss.
    """
    if not (0 < min_lr < max_lr) or steps < 2:
        raise ValueError("need 0 < min_lr < max_lr and steps >= 2")
    base = [float(g["lr"]) for g in optimizer.param_groups]
    ref = base[reference_group]
    out = LRSweep()
    avg = 0.0
    for i in range(steps):
        lr = min_lr * (max_lr / min_lr) ** (i / (steps - 1))
        for g, b in zip(optimizer.param_groups, base):
            g["lr"] = b * lr / ref
        loss = float(step_fn(next(batches)))
        if not math.isfinite(loss):
            out.diverged_at = lr
            break
        avg = beta * avg + (1 - beta) * loss
        sm = avg / (1 - beta ** (i + 1))
        out.lrs.append(lr)
        out.losses.append(loss)
        out.smoothed.append(sm)
        if progress:
            progress(i + 1, steps, lr, sm)
        if i > 10 and sm > diverge * min(out.smoothed):
            out.diverged_at = lr
            break
    for g, b in zip(optimizer.param_groups, base):
        g["lr"] = b
    return out

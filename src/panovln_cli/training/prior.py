"""The loss floor of a policy that ignores its inputs: an action n-gram prior over the targets.

Eq. 1 averages ``-log p(a*_i | O, a*_<i)`` over the H positions. A model that ignores the
observations O (images and instruction) can still predict each target word from its position and
the words before it (``forward`` follows ``forward``, ``stop`` follows ``stop``). The in-sample
n-gram estimate below (context: the position, capped at ``context``, and the previous ``context``
target words) is the lowest loss such a model reaches on the training set; a training loss that
stays at it means the policy has not learned to use what it sees or reads. ``panovln train``
reports it at the start and in ``samples.json``.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Sequence

PRIOR_CONTEXT = 8  # previous target words the prior conditions on


def input_free_prior(targets: Sequence[Sequence[str]], context: int = PRIOR_CONTEXT) -> dict[str, float]:
    """In-sample NLL (mean over all target words, nats) and accuracy of the n-gram prior."""
    if context < 0:
        raise ValueError("context must be >= 0")
    counts: dict[tuple, Counter] = defaultdict(Counter)

    def ctx(t: Sequence[str], i: int) -> tuple:
        return (min(i, context), tuple(t[max(0, i - context):i]))

    for t in targets:
        for i, a in enumerate(t):
            counts[ctx(t, i)][a] += 1
    nll, hits, n = 0.0, 0, 0
    for t in targets:
        for i, a in enumerate(t):
            c = counts[ctx(t, i)]
            nll -= math.log(c[a] / sum(c.values()))
            hits += c.most_common(1)[0][0] == a
            n += 1
    if n == 0:
        return {"nll": float("nan"), "accuracy": float("nan"), "context": context}
    return {"nll": nll / n, "accuracy": hits / n, "context": context}

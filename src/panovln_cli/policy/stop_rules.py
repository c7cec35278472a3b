"""Stop rules applied while decoding (:mod:`.decoding`): per-row changes of the greedy choice of
``stop`` from its q (Eq. 2, the softmax over the four action words' scores).

* :func:`gate_stop` forbids a weak ``stop`` (``policy.stop_min_confidence``, and the veto of
  ``policy.stop_verifier`` where the agent is not in the goal room: a threshold above 1);
* :func:`confirm_stop` asks for one at the plan's first position (``policy.stop_verifier_confirm``,
  where the verifier is confident that the agent stands in the goal room).

Evaluation-time levers, off in the paper presets.
"""

from __future__ import annotations

from ..actions import ACTIONS


def gate_stop(scores, choice, min_stop_q):
    """``choice`` (argmax of the (B, 4) word scores) with each ``stop`` whose q (Eq. 2, softmax over the
    four words) is below ``min_stop_q`` replaced by the best other word (``policy.stop_min_confidence``).
    ``min_stop_q``: one float for the batch or one per row (above 1: no stop at all for that row, what
    ``policy.stop_verifier`` sets where the agent is not in the goal room)."""
    import torch

    if isinstance(min_stop_q, (int, float)):
        if min_stop_q <= 0:
            return choice
    else:
        min_stop_q = torch.as_tensor(min_stop_q, dtype=torch.float64, device=scores.device)
        if not bool((min_stop_q > 0).any()):
            return choice
    stop = ACTIONS.index("stop")
    q_stop = torch.softmax(scores.double(), dim=1)[:, stop]
    others = scores.clone()
    others[:, stop] = float("-inf")
    return torch.where((choice == stop) & (q_stop < min_stop_q), others.argmax(dim=1), choice)


def confirm_stop(scores, choice, first_stop_q):
    """``choice`` at the plan's first position with ``stop`` chosen wherever its q (Eq. 2) reaches
    ``first_stop_q``: one value per row, above 1 for rows left alone (``policy.stop_verifier_confirm``
    sets it where the verifier is confident that the agent stands in the goal room); None: unchanged."""
    import torch

    if first_stop_q is None:
        return choice
    first_stop_q = torch.as_tensor(first_stop_q, dtype=torch.float64, device=scores.device)
    if not bool((first_stop_q <= 1).any()):
        return choice
    stop = ACTIONS.index("stop")
    q_stop = torch.softmax(scores.double(), dim=1)[:, stop]
    return torch.where(q_stop >= first_stop_q, torch.full_like(choice, stop), choice)

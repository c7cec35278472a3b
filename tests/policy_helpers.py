"""Tiny policies with a known behaviour, built from random ones (shared by policy and training tests)."""

from __future__ import annotations

from panovln_cli.actions import ACTIONS


def stop_loving(policy):
    """Every action word gets the stop word's logit: greedy ties go to the first word, ``stop``."""
    import torch

    v, head = policy.vocab, policy.network.vlm.get_output_embeddings()
    with torch.no_grad():
        for cands in (v.first, v.later):
            stop = cands[ACTIONS.index("stop")][0]
            for c in cands:
                head.weight[c[0]] = head.weight[stop]
    return policy


def goal_room_verifier(policy, bias: float):
    """A goal-room head that answers P(in the goal room) = sigmoid(bias) everywhere."""
    import torch

    with torch.no_grad():
        policy.network.goal_room_head.weight.zero_()
        policy.network.goal_room_head.bias.fill_(bias)
    return policy

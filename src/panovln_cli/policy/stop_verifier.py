"""A stop verifier (``policy.stop_verifier``): a second policy checkpoint with a goal-room head
(``policy.goal_room_head``, trained with ``train.goal_room_weight``) that vetoes the navigator's stops.

At every call the verifier sees the same input as the navigator and estimates P(the agent stands in the
instruction's goal room). Where it is below ``policy.stop_verifier_threshold`` the navigator's decoding
may not choose ``stop`` at any position of that plan (:func:`.stop_rules.gate_stop` with a threshold above
1); elsewhere decoding is unchanged. With ``policy.stop_verifier_confirm`` the verifier also asks for a
stop: where its probability reaches that value, the plan's first action is ``stop`` if the navigator gives
it a q of at least ``policy.stop_verifier_confirm_q`` (:func:`.stop_rules.confirm_stop`), because a vetoed
navigator rarely proposes a stop again when it reaches the goal. The stopping diagnostic (``benchmarks/stop_rooms.py``) is why: the
shipped navigator's wrong stops lie in a room of another type than the goal's in 90% of val_dev episodes,
while a goal-room head reaches 92% balanced accuracy on val_dev states (``benchmarks/probe_goal_room.py``).
An evaluation-time lever, off in the paper presets.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..errors import ConfigError

NO_STOP = 2.0  # a min-stop-q above any q: no stop at all


def load_stop_verifier(cfg: Any, navigator: Any) -> Any:
    """The verifier policy of ``cfg.stop_verifier`` with the navigator's run-time settings (device,
    threads, range network), checked: it has a goal-room head and needs no input the navigator lacks."""
    from .model import PanoVLNPolicy

    path = str(cfg.stop_verifier)
    confirm = cfg.stop_verifier_confirm
    if confirm is not None and confirm < cfg.stop_verifier_threshold:
        raise ConfigError(f"policy.stop_verifier_confirm {confirm:g} is below policy.stop_verifier_threshold "
                          f"{cfg.stop_verifier_threshold:g}: the verifier would both forbid and ask for a stop",
                          where="policy.stop_verifier_confirm",
                          fix="set it at or above the threshold, or null for the veto alone")
    runtime = cfg.model_copy(update={"stop_verifier": None, "stop_min_confidence": None,
                                     "stop_verifier_confirm": None})
    verifier = PanoVLNPolicy.from_pretrained(path, runtime=runtime)
    if verifier.network.goal_room_head is None:
        raise ConfigError(f"the stop verifier {path} has no goal-room head", where="policy.stop_verifier",
                          fix="point it at a checkpoint trained with --set policy.goal_room_head=true "
                              "--set train.goal_room_weight=W")
    if verifier.needs_depth and not navigator.needs_depth:
        raise ConfigError(f"the stop verifier {path} reads simulator depth, which this navigator's calls do "
                          "not carry", where="policy.stop_verifier",
                          fix="use a verifier with the navigator's geometry input, or set "
                              "policy.geometry.range_from_rgb for both")
    return verifier


def goal_room_probabilities(policy: Any, inputs: Sequence[Any]) -> list[float]:
    """P(the agent stands in the instruction's goal room) per input, from ``policy``'s goal-room head on
    the hidden state that predicts the first action word: the last prompt position, as in training. The
    inputs are prepared, encoded and fused as for a plan (the episodes keep their history caches) and
    prefilled as one left-padded batch, so the last position is every sample's own last token."""
    import torch

    from .decoding import collate_prefills
    from .model import torch_threads

    head = policy.network.goal_room_head
    if head is None:
        raise ConfigError(f"policy {policy.source} has no goal-room head", where="policy.stop_verifier",
                          fix="train the verifier with --set policy.goal_room_head=true "
                              "--set train.goal_room_weight=W")
    policy._keep_buckets(len(inputs))
    samples = [policy._prepare(inp) for inp in inputs]
    policy._encode(samples)
    with torch.inference_mode(), torch_threads(policy.cpu_threads):
        policy._fuse_geometry(samples)
        batch, _ = collate_prefills(policy._prefills(samples), pad_token_id=policy.pad_token_id)
        res = policy.network.vlm(**batch, output_hidden_states=True, logits_to_keep=1)
        p = torch.sigmoid(head(res.hidden_states[-1][:, -1]).float()).squeeze(-1)
    policy.calls += len(inputs)
    return [float(v) for v in p]


def verified_min_stop_q(base: float, goal_room_p: Sequence[float], threshold: float) -> list[float]:
    """Per call: ``base`` (``policy.stop_min_confidence``) where the verifier's goal-room probability
    reaches ``threshold``, :data:`NO_STOP` where it does not."""
    return [float(base) if p >= threshold else NO_STOP for p in goal_room_p]


def confirmed_first_stop_q(goal_room_p: Sequence[float], confirm: float | None, q: float) -> list[float] | None:
    """Per call: the navigator's least q(stop) at the first position for a stop to be asked for — ``q``
    (``policy.stop_verifier_confirm_q``) where the verifier's goal-room probability reaches ``confirm``
    (``policy.stop_verifier_confirm``), :data:`NO_STOP` (never) elsewhere; None when ``confirm`` is off."""
    if confirm is None:
        return None
    return [float(q) if p >= confirm else NO_STOP for p in goal_room_p]

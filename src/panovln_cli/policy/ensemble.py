"""Lockstep decoding: an ensemble of navigators (``policy.ensemble``) and the mirror view (``policy.mirror_tta``).

Every call, each member prepares, encodes and prefills the same inputs as the policy on its own
network (its own history and prompt caches, per episode), and decoding follows, at every position,
the mean of the networks' q over the four actions (Eq. 2); the chosen word is fed to every network
(:func:`.decode_step.mixture_scores`). The plan's q is that mean, so CGE reads the ensemble's
uncertainty. Members are independently trained checkpoints with the policy's horizon and action
words (e.g. the same recipe from another ``policy.seed``). The mirror view (:mod:`.mirror`) is one more
stream of the policy's own network on the mirrored calls, read through the left/right swap
(:func:`lockstep_streams`). Evaluation-time levers, off in the paper presets.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..errors import ConfigError


def check_lockstep(policy: Any) -> None:
    """Lockstep decoding (``policy.ensemble``, ``policy.mirror_tta``) needs one token per action word and
    M-RoPE positions (the batched single-token decoder); refused at load time otherwise (exit 2)."""
    vlm = policy.network.vlm
    if not policy.vocab.single_token or not hasattr(getattr(vlm, "model", None), "rope_deltas"):
        key = "policy.ensemble" if policy.cfg.ensemble else "policy.mirror_tta"
        raise ConfigError(f"{key} decodes in lockstep, which needs action words of one token each and an M-RoPE "
                          f"model; {policy.source} has neither or not both", where=key,
                          fix="use a Qwen3.5 / Qwen3-VL / Qwen2.5-VL checkpoint with its own tokenizer, or turn it off")


def load_ensemble(cfg: Any, navigator: Any) -> list[Any]:
    """The member policies of ``cfg.ensemble``, with the navigator's run-time settings (device, threads,
    range network), checked: same horizon and action words, no input the navigator's calls lack."""
    from .model import PanoVLNPolicy

    runtime = cfg.model_copy(update={"ensemble": [], "stop_verifier": None, "stop_min_confidence": None,
                                     "stop_verifier_confirm": None})
    members = []
    for k, path in enumerate(cfg.ensemble):
        where = f"policy.ensemble[{k}]"
        member = PanoVLNPolicy.from_pretrained(str(path), runtime=runtime)
        if member.horizon != navigator.horizon:
            raise ConfigError(f"the ensemble member {path} decodes H = {member.horizon} words, this policy "
                              f"{navigator.horizon}", where=where, fix="use members trained with the same horizon")
        if member.vocab != navigator.vocab:
            raise ConfigError(f"the ensemble member {path} encodes the action words with other token ids",
                              where=where, fix="use members with the policy's tokenizer (the same backbone)")
        if member.needs_depth and not navigator.needs_depth:
            raise ConfigError(f"the ensemble member {path} reads simulator depth, which this policy's calls do "
                              "not carry", where=where,
                              fix="use members with the policy's geometry input, or set "
                                  "policy.geometry.range_from_rgb")
        if member.render_size != navigator.render_size:
            raise ConfigError(f"the ensemble member {path} wants its panoramas rendered at {member.render_size}, "
                              f"this policy at {navigator.render_size}", where=where,
                              fix="use members with the policy's geometry encoder")
        members.append(member)
    return members


def member_decoder_inputs(member: Any, inputs: Sequence[Any], perm: Sequence[int] | None = None) -> Any:
    """The :class:`.decode_step.StreamInputs` of one member (or of the policy itself on mirrored inputs,
    with ``perm``) for a batch of inputs, its caches kept per episode."""
    import torch

    from .decode_step import StreamInputs
    from .history_cache import episode_key
    from .model import torch_threads

    member._keep_buckets(len(inputs))
    samples = [member._prepare(inp) for inp in inputs]
    member._encode(samples)
    with torch.inference_mode(), torch_threads(member.cpu_threads):
        member._fuse_geometry(samples)
        prefills = member._prefills(samples)
    prefixes = None
    if member.prefixes is not None:
        prefixes = [member.prefixes.lookup(member.network.vlm, episode_key(s["inp"].episode_id), p)
                    for s, p in zip(samples, prefills)]
    return StreamInputs(member.network.vlm, prefills, prefixes, perm)


def lockstep_streams(policy: Any, inputs: Sequence[Any]) -> list[Any]:
    """The extra decoding streams of a call: each ensemble member on the inputs, and with
    ``policy.mirror_tta`` the policy itself on their mirror images (:mod:`.mirror`)."""
    streams = [member_decoder_inputs(m, inputs) for m in policy.members]
    if policy.cfg.mirror_tta:
        from .mirror import MIRROR_ACTIONS, mirror_input

        policy._keep_buckets(2 * len(inputs))  # the mirrored calls keep their own cache buckets
        streams.append(member_decoder_inputs(policy, [mirror_input(i) for i in inputs], MIRROR_ACTIONS))
    return streams


def reset_lockstep(policy: Any, episode: Any = None, sim: Any = None) -> None:
    """A new episode for the members, and for the mirrored calls' own history and prompt caches."""
    for m in policy.members:
        m.reset(episode, sim)
    if policy.cfg.mirror_tta:
        from .mirror import mirror_key

        policy.cache.reset(mirror_key(episode))
        if policy.prefixes is not None:
            policy.prefixes.reset(mirror_key(episode))

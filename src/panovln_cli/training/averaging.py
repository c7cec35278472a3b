"""Checkpoint averaging: the uniform mean of the weights of several checkpoints of one run.

A cheap stand-in for weight averaging during training (SWA, Polyak): the last few checkpoints of a
cosine schedule sit around one basin, and their mean is often a better policy than any of them. Every
floating-point tensor of the network (VLM, fusion, auxiliary heads) is averaged in float64 and cast
back; integer buffers and everything that is not a weight (config, processor, tokenizer) come from the
last checkpoint. The checkpoints must share one architecture, or nothing is written.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..errors import DataError


def average_state_dicts(states: Sequence[dict[str, Any]], names: Sequence[str]) -> dict[str, Any]:
    """Uniform mean of ``states`` (same keys and shapes; ``names`` label them in errors)."""
    import torch

    if not states:
        raise DataError("no checkpoints to average", fix="name two or more checkpoint directories")
    ref = states[-1]
    for st, name in zip(states, names):
        if set(st) != set(ref):
            extra, missing = sorted(set(st) - set(ref))[:3], sorted(set(ref) - set(st))[:3]
            raise DataError(f"checkpoint {name} has other weights than {names[-1]} (extra {extra}, "
                            f"missing {missing})", where=name, fix="average checkpoints of one run only")
        for k, v in st.items():
            if tuple(v.shape) != tuple(ref[k].shape):
                raise DataError(f"checkpoint {name}: {k} has shape {tuple(v.shape)}, {names[-1]} "
                                f"{tuple(ref[k].shape)}", where=name, fix="average checkpoints of one run only")
    out = {}
    for k, v in ref.items():
        if v.is_floating_point():
            out[k] = torch.stack([st[k].double() for st in states]).mean(dim=0).to(v.dtype)
        else:
            out[k] = v.clone()
    return out


def average_checkpoints(sources: Sequence[str], out: str) -> dict[str, Any]:
    """Write the average of the policy checkpoints ``sources`` to ``out`` (atomically); returns a summary."""
    from ..policy.model import PanoVLNPolicy

    sources = [str(s) for s in sources]
    if len(sources) < 2:
        raise DataError(f"averaging needs two or more checkpoints, got {len(sources)}",
                        fix="name several checkpoint directories of one run, e.g. RUN/checkpoints/step-0*")
    policies = [PanoVLNPolicy.from_pretrained(s) for s in sources]
    states = [p.network.state_dict() for p in policies]
    mean = average_state_dicts(states, sources)
    last = policies[-1]
    last.network.load_state_dict(mean)
    last.save_pretrained(out)
    n = sum(int(v.numel()) for v in mean.values() if v.is_floating_point())
    return {"sources": sources, "out": str(out), "tensors": len(mean), "averaged_parameters": n}

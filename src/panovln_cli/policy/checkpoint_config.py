"""The settings a PanoVLN checkpoint directory was saved with (``panovln_policy.json``), merged with the
caller's run-time settings, and the error for a directory that is not a checkpoint."""

from __future__ import annotations

import os
from pathlib import Path

from ..config.sections.policy import PolicyConfig
from ..errors import ConfigError, DataError
from ..fileio import read_json
from .network_build import POLICY_FILE

FORMAT = "panovln-policy"
VERSION = 1
RUNTIME_FIELDS = ("device", "dtype", "attn_implementation", "history_cache", "prefix_cache", "cpu_threads",
                  "mirror_tta")


def _not_a_checkpoint(path: str) -> DataError:
    """A missing or wrong checkpoint directory, with the checkpoints found inside it (a training
    run's ``OUT`` holds them under ``checkpoints/``)."""
    fix = ("pass --checkpoint DIR (or --set policy.checkpoint=DIR): a directory written by 'panovln train' "
           "(OUT/checkpoints/latest or a step-N directory) or PanoVLNPolicy.save_pretrained; a table "
           "preset's policy.checkpoint is a placeholder for yours")
    if not os.path.isdir(path):
        return DataError(f"checkpoint directory not found: {path}", where=path, fix=fix)
    inside = sorted(str(p.parent) for pat in (f"*/{POLICY_FILE}", f"*/*/{POLICY_FILE}")
                    for p in Path(path).glob(pat))
    if inside:
        fix = "it holds checkpoint(s): " + ", ".join(inside[-3:]) + "; pass one of them"
    return DataError(f"'{path}' is not a PanoVLN checkpoint (no {POLICY_FILE})", where=path, fix=fix)


def checkpoint_policy_config(path: str, runtime: PolicyConfig | None = None) -> PolicyConfig:
    """The policy settings a checkpoint directory was saved with (its ``panovln_policy.json``), with
    ``runtime``'s run-time fields (device, dtype, caches, threads, a stop gate or a range network set at
    run time)."""
    pfile = os.path.join(path, POLICY_FILE)
    if not os.path.isfile(pfile):
        raise _not_a_checkpoint(str(path))
    meta = read_json(pfile)
    if meta.get("format") != FORMAT or int(meta.get("version", 0)) > VERSION:
        raise DataError(f"unsupported checkpoint format {meta.get('format')} v{meta.get('version')}", where=pfile)
    data = dict(meta["policy"])
    if runtime is not None:
        data.update({k: getattr(runtime, k) for k in RUNTIME_FIELDS})
        if runtime.stop_min_confidence is not None:  # set at run time: overrides the checkpoint's
            data["stop_min_confidence"] = runtime.stop_min_confidence
        if runtime.stop_verifier:  # a second network that vetoes stops: run time too
            data["stop_verifier"] = runtime.stop_verifier
            data["stop_verifier_threshold"] = runtime.stop_verifier_threshold
            data["stop_verifier_confirm"] = runtime.stop_verifier_confirm
            data["stop_verifier_confirm_q"] = runtime.stop_verifier_confirm_q
        if runtime.ensemble:  # networks decoded in lockstep with this one: run time too
            data["ensemble"] = list(runtime.ensemble)
        if runtime.geometry.range_from_rgb:  # where the depth encoder's range comes from: run time too
            data["geometry"] = {**dict(data.get("geometry") or {}), "range_from_rgb": runtime.geometry.range_from_rgb}
    try:
        return PolicyConfig(**data)
    except Exception as e:
        raise ConfigError(f"invalid policy settings in the checkpoint: {e}", where=pfile) from e

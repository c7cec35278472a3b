"""Loading the official PanoVGGT checkpoint into :class:`~panovln_cli.policy.panovggt.Aggregator`.

Key layouts accepted: ``model_state_dict`` / ``model`` / ``state_dict`` (or a bare state dict), with
or without a ``module.`` prefix; head keys we do not use are reported, missing aggregator tensors
are a :class:`~panovln_cli.errors.DataError`. Local ``.pt`` / ``.safetensors`` files, directories,
or a hub id (downloaded only when asked).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch

if TYPE_CHECKING:
    from .panovggt import Aggregator, PanoVGGTConfig

PANOVGGT_HUB_ID = "YijingGuo/PanoVGGT"  # huggingface.co/YijingGuo/PanoVGGT
PANOVGGT_FILENAME = "model.pt"
STATE_DICT_KEYS = ("model_state_dict", "model", "state_dict")


@dataclass
class LoadReport:
    """What :func:`load_panovggt` did with the checkpoint's keys."""

    source: str
    loaded: int
    unused: list[str]  # keys outside the aggregator (heads we do not use)
    unexpected: list[str]  # keys under ``aggregator.`` that this implementation has no slot for

    def summary(self) -> str:
        heads = sorted({k.split(".", 1)[0] for k in self.unused})
        return (f"PanoVGGT aggregator: {self.loaded} tensors from {self.source}; "
                f"{len(self.unused)} unused keys ({', '.join(heads) or 'none'}); "
                f"{len(self.unexpected)} unexpected aggregator keys")


def extract_state_dict(obj) -> dict[str, torch.Tensor]:
    """The official layout: a dict, maybe nested under one of ``STATE_DICT_KEYS``, maybe ``module.``-prefixed."""
    from ..errors import DataError

    for key in STATE_DICT_KEYS:
        if isinstance(obj, dict) and isinstance(obj.get(key), dict):
            obj = obj[key]
            break
    if not isinstance(obj, dict) or not obj:
        raise DataError("the PanoVGGT checkpoint holds no state dict",
                        fix=f"pass the official model.pt (state dict under one of {STATE_DICT_KEYS})")
    return {(k.removeprefix("module.")): v for k, v in obj.items() if torch.is_tensor(v)}


def resolve_checkpoint(path_or_hub_id: str) -> str:
    """A local file, a directory holding ``model.safetensors``/``model.pt``, or a hub id
    ``owner/name`` (optionally ``owner/name:filename``) fetched lazily with ``hf_hub_download``."""
    import os

    from ..errors import DataError, MissingDependencyError

    p = os.path.expanduser(path_or_hub_id)
    if os.path.isfile(p):
        return p
    if os.path.isdir(p):
        for name in ("model.safetensors", PANOVGGT_FILENAME, "model_lowres.pt"):
            if os.path.isfile(os.path.join(p, name)):
                return os.path.join(p, name)
        raise DataError("no PanoVGGT weights in the directory", where=p,
                        fix="put model.pt (huggingface.co/YijingGuo/PanoVGGT) or model.safetensors there")
    repo, _, filename = path_or_hub_id.partition(":")
    if repo.count("/") != 1 or repo.startswith((".", "/", "~")) or repo.endswith((".pt", ".pth", ".safetensors")):
        raise DataError("PanoVGGT checkpoint not found", where=path_or_hub_id,
                        fix="give an existing model.pt / .safetensors file or a hub id like YijingGuo/PanoVGGT")
    try:
        from huggingface_hub import hf_hub_download
    except ImportError as e:  # pragma: no cover - huggingface_hub ships with transformers
        raise MissingDependencyError("huggingface_hub", install="pip install huggingface_hub",
                                     purpose="downloading PanoVGGT weights") from e
    try:
        return hf_hub_download(repo_id=repo, filename=filename or PANOVGGT_FILENAME)
    except Exception as e:
        raise DataError(f"could not fetch PanoVGGT weights from the hub: {e}", where=path_or_hub_id,
                        fix="download model.pt yourself and set policy.geometry.checkpoint to its path") from e


def read_checkpoint(path: str, allow_pickle: bool = False) -> dict[str, torch.Tensor]:
    from ..errors import DataError

    try:
        if path.endswith(".safetensors"):
            from safetensors.torch import load_file

            return extract_state_dict(load_file(path))
        try:
            try:  # memory-map the (multi-GB) file; legacy non-zip files cannot be mapped
                obj = torch.load(path, map_location="cpu", weights_only=True, mmap=True)
            except RuntimeError as e:
                if "mmap" not in str(e):
                    raise
                obj = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as e:
            if not isinstance(e, __import__("pickle").UnpicklingError):
                raise
            if allow_pickle:  # user opted in: trusted file
                obj = torch.load(path, map_location="cpu", weights_only=False)
            else:  # the official training checkpoint (optimizer, scaler, args): read without running anything
                from ..torch_checkpoint import load_training_checkpoint

                obj = load_training_checkpoint(path)
    except DataError:
        raise
    except Exception as e:
        raise DataError(f"cannot read the PanoVGGT checkpoint: {e}", where=path,
                        fix="use the official model.pt; if it holds pickled objects and you trust it, "
                            "set policy.geometry.allow_pickle=true") from e
    return extract_state_dict(obj)


def load_aggregator_state(model: Aggregator, state: dict[str, torch.Tensor], source: str = "state dict") -> LoadReport:
    """Load the ``aggregator.*`` tensors of an official state dict into ``model`` (heads ignored)."""
    from ..errors import DataError

    if any(k.startswith("aggregator.") for k in state):
        agg = {k[len("aggregator."):]: v for k, v in state.items() if k.startswith("aggregator.")}
        unused = sorted(k for k in state if not k.startswith("aggregator."))
    else:  # a bare aggregator state dict
        agg, unused = dict(state), []
    own = model.state_dict()
    missing = [k for k in own if k not in agg]
    if missing:
        raise DataError(f"the checkpoint lacks {len(missing)} PanoVGGT aggregator tensors, e.g. "
                        f"{', '.join(missing[:4])}", where=source,
                        fix="use the official PanoVGGT model.pt (keys 'aggregator.*')")
    bad = [f"{k} {tuple(agg[k].shape)} vs {tuple(v.shape)}" for k, v in own.items() if agg[k].shape != v.shape]
    if bad:
        raise DataError(f"PanoVGGT checkpoint shapes do not match this model size: {'; '.join(bad[:3])}",
                        where=source, fix="set policy.geometry.tiny to match the checkpoint (full size for model.pt)")
    unexpected = sorted(k for k in agg if k not in own)
    model.load_state_dict({k: agg[k] for k in own}, strict=True)
    return LoadReport(source=source, loaded=len(own), unused=unused, unexpected=unexpected)


def load_panovggt(path_or_hub_id: str = PANOVGGT_HUB_ID, config: PanoVGGTConfig | None = None, *,
                  device=None, dtype=None, allow_pickle: bool = False) -> tuple[Aggregator, LoadReport]:
    """Build the aggregator and load the official weights (local file/dir or hub id)."""
    path = resolve_checkpoint(path_or_hub_id)
    state = read_checkpoint(path, allow_pickle=allow_pickle)
    with torch.device("meta"):  # no random init: every tensor is overwritten by the checkpoint
        from .panovggt import Aggregator, PanoVGGTConfig

        model = Aggregator(config or PanoVGGTConfig())
    if dtype is not None:
        model = model.to(dtype=dtype)
    model = model.to_empty(device=device or "cpu")
    report = load_aggregator_state(model, state, source=path)  # copy_ casts fp32 weights to dtype
    return model, report

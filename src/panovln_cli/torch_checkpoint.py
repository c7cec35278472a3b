"""Reading PyTorch *training* checkpoints safely (no arbitrary unpickling), e.g. PanoVGGT's official
``model.pt``, which upstream saves as ``{"model": state_dict, "optimizer": ..., "epoch"/"steps": ...,
"scaler": ...}`` and loads with ``weights_only=False``.

:func:`load_training_checkpoint` first uses torch's ``weights_only`` unpickler with an allow-list of
the plain non-tensor types such files hold (numpy scalars and dtypes, ``argparse.Namespace``); if
the file still names another global, it is read by an unpickler that resolves only torch's
weights-only globals and that allow-list, and turns every other global into an inert placeholder:
nothing from the file is ever called. :func:`model_state_dict` takes the model's tensors out, and
:func:`convert_to_safetensors` (``python -m panovln_cli.torch_checkpoint model.pt model.safetensors``)
writes them once as ``model.safetensors``, which every loader here reads first.
"""

from __future__ import annotations

import argparse
import pickle
import sys
from pathlib import Path
from typing import Any

from .errors import DataError

STATE_DICT_KEYS = ("model_state_dict", "model", "state_dict")


def _numpy_globals() -> list[Any]:
    import numpy as np

    try:
        from numpy._core.multiarray import scalar
    except ImportError:  # numpy < 2
        from numpy.core.multiarray import scalar  # type: ignore[no-redef]
    kinds = [np.float16, np.float32, np.float64, np.int8, np.int16, np.int32, np.int64, np.uint8, np.bool_]
    return [scalar, np.dtype, *(type(np.dtype(k)) for k in kinds)]


def allowed_globals() -> list[Any]:
    """The non-tensor types a training checkpoint may hold besides torch's weights-only set."""
    return [*_numpy_globals(), argparse.Namespace]


class Inert:
    """Stands in for any global a checkpoint names outside the allow-list; never runs its code."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs, self.state = args, kwargs, None

    def __setstate__(self, state: Any) -> None:
        self.state = state

    def __repr__(self) -> str:
        return f"<inert {type(self).__qualname__}>"


def _inert_class(module: str, name: str) -> type:
    return type(f"{module}.{name}", (Inert,), {"__module__": "panovln_cli.torch_checkpoint"})


class _RestrictedPickle:
    """A ``pickle_module`` for ``torch.load`` whose Unpickler resolves only allow-listed globals."""

    class Unpickler(pickle.Unpickler):
        def find_class(self, module: str, name: str) -> Any:
            from torch._weights_only_unpickler import _get_allowed_globals

            allowed = dict(_get_allowed_globals())  # a copy: torch caches that dict, never widen it globally
            allowed.update({f"{g.__module__}.{g.__qualname__}": g for g in allowed_globals()})
            obj = allowed.get(f"{module}.{name}")
            return obj if obj is not None else _inert_class(module, name)

    @staticmethod
    def load(f: Any, **kwargs: Any) -> Any:  # legacy (non-zip) files: restricted as well
        return _RestrictedPickle.Unpickler(f, **kwargs).load()

    @staticmethod
    def loads(data: bytes, **kwargs: Any) -> Any:
        import io

        return _RestrictedPickle.Unpickler(io.BytesIO(data), **kwargs).load()

    __name__ = "panovln_restricted_pickle"


def load_training_checkpoint(path: str | Path) -> Any:
    """The object in a ``.pt`` file, read without executing anything it names (see the module doc)."""
    import torch

    p = str(path)
    try:
        with torch.serialization.safe_globals(allowed_globals()):
            return torch.load(p, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        pass  # another global: fall through to the inert reader
    except (OSError, RuntimeError, EOFError) as e:
        raise DataError(f"cannot read the checkpoint: {e}", where=p,
                        fix="re-download it (the file is missing, truncated or not a torch checkpoint)") from e
    try:
        return torch.load(p, map_location="cpu", weights_only=False, pickle_module=_RestrictedPickle)
    except Exception as e:
        raise DataError(f"cannot read the checkpoint: {e}", where=p,
                        fix="re-download it, or convert it where it was written: save model.state_dict() "
                            "with safetensors") from e


def model_state_dict(obj: Any, where: str = "checkpoint") -> dict[str, Any]:
    """The model's tensors: under ``model_state_dict`` / ``model`` / ``state_dict`` or the top level,
    ``module.`` prefixes (DDP) removed; everything that is not a tensor is dropped."""
    import torch

    for key in STATE_DICT_KEYS:
        if isinstance(obj, dict) and isinstance(obj.get(key), dict):
            obj = obj[key]
            break
    state = {str(k).removeprefix("module."): v for k, v in obj.items() if torch.is_tensor(v)} \
        if isinstance(obj, dict) else {}
    if not state:
        raise DataError("the checkpoint holds no model state dict", where=where,
                        fix=f"pass a training checkpoint with the model's tensors under one of {STATE_DICT_KEYS}")
    return state


def convert_to_safetensors(src: str | Path, dst: str | Path) -> int:
    """Write the model tensors of a training checkpoint as safetensors (atomically); returns the count."""
    import os

    from safetensors.torch import save_file

    state = model_state_dict(load_training_checkpoint(src), where=str(src))
    out = Path(dst)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    save_file({k: v.detach().contiguous().clone() for k, v in state.items()}, str(tmp))
    os.replace(tmp, out)
    return len(state)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m panovln_cli.torch_checkpoint",
                                 description="convert a training checkpoint (e.g. PanoVGGT model.pt) to "
                                             "model.safetensors without unpickling arbitrary objects")
    ap.add_argument("src")
    ap.add_argument("dst")
    a = ap.parse_args(argv)
    try:
        n = convert_to_safetensors(a.src, a.dst)
    except DataError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{n} tensors -> {a.dst}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

"""Atomic training checkpoints: the policy's ``save_pretrained`` layout + the trainer state.

``OUT/checkpoints/step-000500/`` holds the model files (loadable with ``--checkpoint``) and
``trainer_state.pt`` (optimizer, scheduler, RNG states, step, data position). A checkpoint is
written into a temporary sibling directory and renamed into place, then ``OUT/checkpoints/latest``
(a text file with the directory name) is replaced atomically, so a crash never leaves a
half-written checkpoint that ``--resume`` would pick up.
"""

from __future__ import annotations

import os
import random
import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataError
from ..fileio import atomic_write_text

STATE_FILE = "trainer_state.pt"
LATEST = "latest"
_STEP_DIR = re.compile(r"^step-(\d+)$")


def rng_state() -> dict[str, Any]:
    import torch

    st = {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state()}
    if torch.cuda.is_available():
        st["cuda"] = torch.cuda.get_rng_state_all()
    return st


def set_rng_state(st: dict[str, Any]) -> None:
    import torch

    random.setstate(st["python"])
    np.random.set_state(st["numpy"])
    torch.set_rng_state(st["torch"])
    if "cuda" in st and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(st["cuda"])


def save_model_files(model: Any, directory: Path, state_dict: dict | None = None) -> None:
    """The policy's own layout when it has ``save_pretrained``; else ``model.safetensors``."""
    if hasattr(model, "save_pretrained"):
        if state_dict is not None:
            try:
                model.save_pretrained(str(directory), state_dict=state_dict)
                return
            except TypeError:
                pass
        model.save_pretrained(str(directory))
        return
    from safetensors.torch import save_file

    sd = state_dict if state_dict is not None else model.state_dict()
    seen: dict[int, str] = {}
    out = {}
    for k, v in sd.items():  # drop tied duplicates (safetensors refuses shared storage)
        key = v.data_ptr()
        if key in seen and v.numel() > 0:
            continue
        seen[key] = k
        out[k] = v.detach().contiguous().cpu()
    save_file(out, str(directory / "model.safetensors"))


def load_model_files(model: Any, directory: Path) -> None:
    """Load the weights written by :func:`save_model_files` into ``model`` (in place)."""
    if hasattr(model, "load_training_weights"):
        model.load_training_weights(str(directory))
        return
    from safetensors.torch import load_file

    files = sorted(directory.rglob("*.safetensors"))
    if not files:
        raise DataError(f"no *.safetensors weights in {directory}", where=str(directory),
                        fix="resume from a complete checkpoint (see OUT/checkpoints/latest)")
    sd: dict[str, Any] = {}
    for f in files:
        sd.update(load_file(str(f)))
    own = model.state_dict()
    # tolerate a prefix difference (e.g. files saved from an inner module)
    if not set(sd) & set(own):
        for prefix in {k.split(".", 1)[0] + "." for k in own}:
            cand = {prefix + k: v for k, v in sd.items()}
            if set(cand) & set(own):
                sd = cand
                break
    missing, unexpected = model.load_state_dict(sd, strict=False)
    trainable = {n for n, p in model.named_parameters() if p.requires_grad}
    bad = [m for m in missing if m in trainable and not _is_tied(model, m, sd)]
    if bad:
        raise DataError(f"checkpoint {directory} lacks {len(bad)} trainable tensors (e.g. {bad[0]})",
                        where=str(directory), fix="resume with the same policy config that wrote it")


def _is_tied(model: Any, name: str, sd: dict) -> bool:
    params = dict(model.named_parameters(remove_duplicate=False))
    p = params.get(name)
    if p is None:
        return False
    return any(q is p and n in sd for n, q in params.items() if n != name)


def checkpoint_root(out: Path) -> Path:
    return Path(out) / "checkpoints"


def step_dir_name(step: int) -> str:
    return f"step-{step:06d}"


def save_checkpoint(out: Path, step: int, model: Any, trainer_state: dict[str, Any], *,
                    state_dict: dict | None = None, keep: int | None = None,
                    extra_files: Callable[[Path], None] | None = None) -> Path:
    """Write ``OUT/checkpoints/step-N`` atomically and point ``latest`` at it."""
    import torch

    root = checkpoint_root(out)
    root.mkdir(parents=True, exist_ok=True)
    final = root / step_dir_name(step)
    tmp = root / f".tmp-{step_dir_name(step)}-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    save_model_files(model, tmp, state_dict)
    if extra_files is not None:
        extra_files(tmp)
    torch.save(trainer_state, tmp / STATE_FILE)
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    atomic_write_text(root / LATEST, final.name + "\n")
    if keep:
        for old in list_checkpoints(out)[:-keep]:
            if old != final:
                shutil.rmtree(old, ignore_errors=True)
    return final


def list_checkpoints(out: Path) -> list[Path]:
    root = checkpoint_root(out)
    if not root.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in root.iterdir()
             if p.is_dir() and (m := _STEP_DIR.match(p.name)) and (p / STATE_FILE).is_file()]
    return [p for _, p in sorted(found)]


def latest_checkpoint(out: Path) -> Path | None:
    root = checkpoint_root(out)
    ptr = root / LATEST
    if ptr.is_file():
        cand = root / ptr.read_text().strip()
        if (cand / STATE_FILE).is_file():
            return cand
    found = list_checkpoints(out)
    return found[-1] if found else None


def load_trainer_state(directory: Path) -> dict[str, Any]:
    import torch

    path = Path(directory) / STATE_FILE
    if not path.is_file():
        raise DataError(f"no {STATE_FILE} in {directory}", where=str(directory),
                        fix="point --resume at a run directory written by 'panovln train'")
    return torch.load(path, map_location="cpu", weights_only=False)

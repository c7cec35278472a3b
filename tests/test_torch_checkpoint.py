"""PanoVGGT's official ``model.pt`` is a training checkpoint: read it without allow_pickle (issue 16, item 11)."""

from __future__ import annotations

import argparse
import os
import pickle

import numpy as np
import pytest
import torch

from panovln_cli.torch_checkpoint import (
    Inert,
    convert_to_safetensors,
    load_training_checkpoint,
    model_state_dict,
)

MARK = "panovln_pwned_marker"


class Exploit:
    """What a hostile checkpoint could hold: unpickling it would create a file."""

    def __reduce__(self):
        return (os.mknod, (MARK,))


def _official_like(path, hostile: bool = False):
    """The layout upstream's trainer saves: model, optimizer, epoch, steps, scaler (+ numpy scalars, args)."""
    model = torch.nn.Sequential(torch.nn.Linear(4, 3), torch.nn.LayerNorm(3))
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
    model(torch.randn(2, 4)).sum().backward()
    opt.step()
    state = {f"aggregator.{k}": v for k, v in model.state_dict().items()}
    ck = {"model": state, "optimizer": opt.state_dict(), "epoch": 7, "steps": {"train": np.int64(1234)},
          "scaler": torch.amp.GradScaler("cpu").state_dict(), "prev_epoch_metrics": {"loss": np.float64(0.25)},
          "args": argparse.Namespace(lr=1e-4, img_size=518)}
    if hostile:
        ck["extra"] = Exploit()
    torch.save(ck, path)
    return state


def test_plain_weights_only_refuses_the_training_checkpoint(tmp_path):
    p = tmp_path / "model.pt"
    _official_like(p)
    registered = torch.serialization.get_safe_globals()  # other libraries (transformers) may have added some
    torch.serialization.clear_safe_globals()
    try:
        with pytest.raises(pickle.UnpicklingError):
            torch.load(p, weights_only=True)  # what our loader did: the official file is refused
    finally:
        torch.serialization.add_safe_globals(registered)


def test_training_checkpoint_loads_safely_and_yields_the_model_state(tmp_path):
    p = tmp_path / "model.pt"
    want = _official_like(p)
    obj = load_training_checkpoint(p)
    assert obj["epoch"] == 7 and int(obj["steps"]["train"]) == 1234 and obj["args"].img_size == 518
    got = model_state_dict(obj)
    assert set(got) == set(want) and all(torch.equal(got[k], want[k]) for k in want)


def test_unknown_globals_are_never_executed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    p = tmp_path / "model.pt"
    want = _official_like(p, hostile=True)
    obj = load_training_checkpoint(p)
    assert not (tmp_path / MARK).exists()  # os.mknod was not called
    assert isinstance(obj["extra"], Inert)
    assert set(model_state_dict(obj)) == set(want)


def test_conversion_to_safetensors_feeds_the_panovggt_loader(tmp_path):
    from panovln_cli.policy.panovggt_loader import read_checkpoint, resolve_checkpoint

    p = tmp_path / "official" / "model.pt"
    p.parent.mkdir()
    want = _official_like(p)
    assert convert_to_safetensors(p, p.parent / "model.safetensors") == len(want)
    path = resolve_checkpoint(str(p.parent))  # a directory: model.safetensors is preferred
    assert path.endswith("model.safetensors")
    got = read_checkpoint(path)  # allow_pickle stays False
    assert all(torch.equal(got[k], want[k]) for k in want)


def test_the_panovggt_loader_reads_the_official_model_pt_without_allow_pickle(tmp_path, monkeypatch):
    from panovln_cli.policy.panovggt_loader import read_checkpoint

    monkeypatch.chdir(tmp_path)
    p = tmp_path / "model.pt"
    want = _official_like(p, hostile=True)
    got = read_checkpoint(str(p))  # allow_pickle stays False; nothing in the file runs
    assert not (tmp_path / MARK).exists()
    assert set(got) == set(want) and all(torch.equal(got[k], want[k]) for k in want)


def test_the_inert_reader_never_widens_torchs_own_allow_list(tmp_path):
    from torch._weights_only_unpickler import _get_allowed_globals

    before = set(_get_allowed_globals())
    p = tmp_path / "model.pt"
    _official_like(p, hostile=True)  # an unknown global forces the inert reader
    load_training_checkpoint(p)
    assert set(_get_allowed_globals()) == before

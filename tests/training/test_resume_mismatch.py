"""``--resume`` with a checkpoint from another network is bad input (exit 2, names the directory), not an internal error."""

from __future__ import annotations

import pytest
import torch

from panovln_cli.errors import DataError
from panovln_cli.training.api import load_policy_weights


def test_mismatched_checkpoint_is_a_data_error(monkeypatch, tmp_path):
    class Saved:  # what from_pretrained gives for a checkpoint of a differently sized network
        network = torch.nn.Sequential(torch.nn.Linear(3, 3), torch.nn.Linear(3, 2))

    monkeypatch.setattr("panovln_cli.policy.model.PanoVLNPolicy.from_pretrained",
                        classmethod(lambda cls, path, runtime=None: Saved()))

    class Cfg:
        policy = None

    live = torch.nn.Sequential(torch.nn.Linear(3, 3))
    with pytest.raises(DataError) as e:
        load_policy_weights(Cfg())(live, tmp_path / "step-000010")
    assert e.value.exit_code == 2 and "step-000010" in str(e.value) and "unexpected" in str(e.value)
    assert "config.resolved.yaml" in e.value.fix


def test_checkpoint_with_other_shapes_is_a_data_error(monkeypatch, tmp_path):
    class Saved:
        network = torch.nn.Sequential(torch.nn.Linear(3, 5))

    monkeypatch.setattr("panovln_cli.policy.model.PanoVLNPolicy.from_pretrained",
                        classmethod(lambda cls, path, runtime=None: Saved()))

    class Cfg:
        policy = None

    with pytest.raises(DataError) as e:
        load_policy_weights(Cfg())(torch.nn.Sequential(torch.nn.Linear(3, 3)), tmp_path / "latest")
    assert "size mismatch" in str(e.value) and e.value.exit_code == 2

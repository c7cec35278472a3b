"""Checkpoint averaging (``panovln train --average``): the mean of several checkpoints' weights."""

from __future__ import annotations

import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config import load_config
from panovln_cli.errors import DataError
from panovln_cli.policy.model import PanoVLNPolicy
from panovln_cli.training.averaging import average_checkpoints, average_state_dicts

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _save(root, name, seed, *extra):
    cfg = load_config("base/cpu", [f"policy.seed={seed}", *extra]).config.policy
    pol = PanoVLNPolicy.from_config(cfg)
    pol.save_pretrained(str(root / name))
    return str(root / name), pol


def test_average_state_dicts_means_floats_and_keeps_integer_buffers():
    a = {"w": torch.tensor([1.0, 3.0]), "n": torch.tensor([5])}
    b = {"w": torch.tensor([3.0, 5.0]), "n": torch.tensor([7])}
    out = average_state_dicts([a, b], ["a", "b"])
    assert out["w"].tolist() == [2.0, 4.0] and out["w"].dtype == torch.float32
    assert out["n"].tolist() == [7]  # not a weight: the last checkpoint's
    with pytest.raises(DataError, match="shape"):
        average_state_dicts([a, {"w": torch.zeros(3), "n": b["n"]}], ["a", "c"])
    with pytest.raises(DataError, match="other weights"):
        average_state_dicts([a, {"w": b["w"]}], ["a", "d"])


def test_averaged_checkpoint_loads_and_holds_the_mean_of_every_weight(tmp_path):
    one, p1 = _save(tmp_path, "one", 0, "policy.goal_room_head=true")
    two, p2 = _save(tmp_path, "two", 1, "policy.goal_room_head=true")
    res = average_checkpoints([one, two], str(tmp_path / "avg"))
    assert res["averaged_parameters"] > 400_000
    avg = PanoVLNPolicy.from_pretrained(str(tmp_path / "avg"))
    s1, s2, sa = p1.network.state_dict(), p2.network.state_dict(), avg.network.state_dict()
    assert set(sa) == set(s1) and any(k.startswith("goal_room_head") for k in sa)
    for k, v in sa.items():
        if v.is_floating_point():
            torch.testing.assert_close(v, (s1[k] + s2[k]) / 2, atol=1e-6, rtol=1e-5)
    differ = [k for k, v in s1.items() if v.is_floating_point() and not torch.equal(v, s2[k])]
    assert len(differ) > 10  # two seeds: the mean is not just a copy of one of them


def test_averaging_refuses_one_checkpoint_and_mixed_architectures(tmp_path):
    one, _ = _save(tmp_path, "one", 0)
    other, _ = _save(tmp_path, "other", 0, "policy.goal_room_head=true")
    with pytest.raises(DataError, match="two or more"):
        average_checkpoints([one], str(tmp_path / "avg"))
    with pytest.raises(DataError, match="other weights") as e:
        average_checkpoints([one, other], str(tmp_path / "avg"))
    assert "one run" in e.value.fix and not (tmp_path / "avg").exists()


def test_cli_average_writes_the_checkpoint_and_checks_its_flags(run_cli, tmp_path, capsys):
    one, _ = _save(tmp_path, "one", 0)
    two, _ = _save(tmp_path, "two", 1)
    assert run_cli("train", "--average", one, "--average", two, "--out", str(tmp_path / "avg")) == 0
    assert "averaged 2 checkpoints" in capsys.readouterr().out
    assert PanoVLNPolicy.from_pretrained(str(tmp_path / "avg")).network is not None
    assert run_cli("train", "--average", one, "--average", two) == 2  # no --out
    assert run_cli("train", "--average", one, "--average", two, "--out", str(tmp_path / "x"), "--resume") == 2
    assert run_cli("train", "--average", one, "--out", str(tmp_path / "y")) == 2  # one checkpoint

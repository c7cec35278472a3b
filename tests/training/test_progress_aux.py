"""The auxiliary route-progress signal: labels, head, loss, checkpoint round trip, config check."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config import load_config
from panovln_cli.errors import ConfigError
from panovln_cli.policy.model import PROGRESS_FILE, PanoVLNPolicy
from panovln_cli.policy.network import first_action_columns
from panovln_cli.training.api import make_policy_loss, policy_loss, progress_loss
from panovln_cli.training.collator import Collator
from panovln_cli.training.dataset import TrainDataset
from panovln_cli.training.samples import TrainSample

H = 4
SETTINGS = [f"policy.horizon={H}", "policy.history_max_frames=1", "policy.current_erp_size=[128,64]",
            "policy.history_erp_size=[64,32]"]


def _cfg(*extra):
    return load_config("smoke/train-tiny", [*SETTINGS, *extra]).config


def _items(progress):
    rng = np.random.default_rng(0)
    out = []
    for i, p in enumerate(progress):
        it = {"instruction": f"walk to the {['kitchen', 'door', 'bed'][i % 3]}" + " then stop" * i,
              "current": rng.integers(0, 255, (64, 128, 3), dtype=np.uint8),
              "history": [rng.integers(0, 255, (32, 64, 3), dtype=np.uint8)], "target": ["forward"] * H}
        if p is not None:
            it["progress"] = p
        out.append(it)
    return out


def test_progress_loss_ignores_unlabelled_items_and_keeps_the_graph():
    pred = torch.tensor([0.0, 2.0, -1.0], requires_grad=True)
    target = torch.tensor([0.5, float("nan"), 1.0])
    want = ((0.5 - 0.5) ** 2 + (torch.sigmoid(torch.tensor(-1.0)) - 1.0) ** 2) / 2
    assert float(progress_loss(pred, target).detach()) == pytest.approx(float(want))
    none = progress_loss(pred, torch.full((3,), float("nan")))
    none.backward()
    assert float(none.detach()) == 0.0 and pred.grad is not None


def test_head_adds_a_weighted_mse_to_eq1_and_round_trips(tmp_path):
    cfg = _cfg("policy.progress_head=true", "train.progress_weight=0.5")
    torch.manual_seed(0)
    policy = PanoVLNPolicy.from_config(cfg)
    net = policy.network
    collate = Collator(net.backbone, cfg.policy)
    batch = collate(_items([0.0, None, 0.75]))
    assert torch.isnan(batch["progress"][1]) and batch["progress"][2] == 0.75
    cols = first_action_columns(batch["labels"], batch["action_positions"])
    assert all(int(batch["action_positions"][b, c + 1]) == 0 for b, c in enumerate(cols.tolist()))

    loss_fn = make_policy_loss(cfg)
    total, stats = loss_fn(net, batch)
    eq1, _ = policy_loss(net, {k: v for k, v in batch.items() if k != "progress"})
    assert float(total.detach()) == pytest.approx(float(eq1.detach()) + 0.5 * stats["progress_mse"], rel=1e-5)
    assert stats["progress_mse"] > 0
    total.backward()
    assert net.progress_head.weight.grad is not None and float(net.progress_head.weight.grad.abs().sum()) > 0

    policy.save_pretrained(str(tmp_path / "ckpt"))
    assert (tmp_path / "ckpt" / PROGRESS_FILE).is_file()
    loaded = PanoVLNPolicy.from_pretrained(str(tmp_path / "ckpt"))
    assert torch.equal(loaded.network.progress_head.weight, net.progress_head.weight)
    plain = PanoVLNPolicy.from_config(_cfg())
    assert plain.network.progress_head is None  # off by default (the paper)


def test_weight_without_a_head_is_a_config_error():
    with pytest.raises(ConfigError) as e:
        make_policy_loss(_cfg("train.progress_weight=0.2"))
    assert e.value.where == "train.progress_weight" and "policy.progress_head=true" in e.value.fix


class _Cache:
    def load(self, key):
        return np.zeros((32, 64, 3), dtype=np.uint8)


def test_dataset_labels_step_over_trajectory_length_for_expert_and_recovery_states_only():
    cfg = _cfg("policy.progress_head=true")
    lengths = {("s", "1"): 11, ("s", "1@dagger1"): 11}
    samples = [TrainSample("1", "s", "go", step, tuple([0] * H), (), source=src)
               for step, src in ((0, "expert"), (5, "recovery"), (10, "expert"), (5, "dagger"))]
    samples[3] = TrainSample("1@dagger1", "s", "go", 5, tuple([0] * H), (), source="dagger")
    ds = TrainDataset(samples, _Cache(), cfg, lengths)
    ds_frames = [ds[i].get("progress") for i in range(4)]
    assert ds_frames == [0.0, 0.5, 1.0, None]

"""The auxiliary goal-room signal: labels from the house sidecar, loss, head, checkpoint round trip."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from line_sim import LineSims
from panovln_cli.actions import FORWARD, LEFT, STOP
from panovln_cli.bench.format import Episode, Goal
from panovln_cli.config import load_config
from panovln_cli.erp import heading_to_quat
from panovln_cli.errors import ConfigError, DataError
from panovln_cli.policy.model import GOAL_ROOM_FILE, PanoVLNPolicy
from panovln_cli.sim.procgen import SIDECAR_VERSION
from panovln_cli.training import goal_room as gr
from panovln_cli.training.api import make_policy_loss, policy_loss
from panovln_cli.training.collator import Collator
from panovln_cli.training.dataset import TrainDataset
from panovln_cli.training.samples import SCENES_DIR_KEY, TrainSample

H = 4
SETTINGS = [f"policy.horizon={H}", "policy.history_max_frames=1", "policy.current_erp_size=[128,64]",
            "policy.history_erp_size=[64,32]"]
ROOMS = [{"id": 0, "type": "hallway", "polygon": [[-1, -1], [-1, 0.5], [1, 0.5], [1, -1]]},
         {"id": 3, "type": "bedroom", "polygon": [[-1, -3], [-1, -1.1], [1, -1.1], [1, -3]]}]


def _cfg(*extra):
    return load_config("smoke/train-tiny", [*SETTINGS, *extra]).config


def _house(tmp_path):
    (tmp_path / "s.json").write_text(json.dumps({"version": SIDECAR_VERSION, "rooms": ROOMS, "doors": [], "objects": []}))
    return str(tmp_path)


def _ep(tmp_path, eid="9", locations=None):
    return Episode(episode_id=eid, scene_id="s.glb", start_position=np.zeros(3), start_rotation=heading_to_quat(0.0),
                   goals=[Goal(np.array([0.0, 0, -2.0]))], instruction_text="walk into the bedroom",
                   gt_actions=[FORWARD] * 4 + [LEFT] + [FORWARD] * 4 + [STOP], gt_locations=locations,
                   extra={SCENES_DIR_KEY: _house(tmp_path)})


def _samples(eid, steps):
    return [TrainSample(eid, "s.glb", "walk into the bedroom", s, tuple([0] * H), ()) for s in steps]


def test_room_at_finds_the_rectangle_and_nothing_in_a_doorway():
    assert gr.room_at(ROOMS, 0.0, 0.0) == 0 and gr.room_at(ROOMS, 0.5, -2.0) == 3
    assert gr.room_at(ROOMS, 0.0, -1.05) is None  # between the rooms (the wall's door gap)
    assert gr.room_at(ROOMS, 5.0, 0.0) is None


def test_labels_mark_the_states_inside_the_goal_room(tmp_path, monkeypatch):
    from panovln_cli.sim import base

    monkeypatch.setattr(base, "SimulatorPerScenesDir", LineSims)
    LineSims.opened = []
    ep = _ep(tmp_path)
    labels = gr.goal_room_labels([ep], _samples("9", range(11)), _cfg().sim)
    # z after each state: 0, -.25, -.5, -.75, -1 (hallway), -1 (turn), -1.25 … -2 (bedroom), -2 (stop)
    assert [labels[("s.glb", "9", s)] for s in range(11)] == [0.0] * 6 + [1.0] * 5
    assert LineSims.opened  # replayed in the simulator: the episode has no recorded locations


def test_recorded_locations_need_no_simulator(tmp_path, monkeypatch):
    from panovln_cli.sim import base

    monkeypatch.setattr(base, "SimulatorPerScenesDir", LineSims)
    LineSims.opened = []
    locs = [np.array([0.0, 0, -0.3 * i]) for i in range(10)]  # bedroom from z = -1.2 (state 4); 10: the stop
    labels = gr.goal_room_labels([_ep(tmp_path, locations=locs)], _samples("9", [0, 3, 4, 9, 10]), _cfg().sim)
    assert [labels[("s.glb", "9", s)] for s in (0, 3, 4, 9, 10)] == [0.0, 0.0, 1.0, 1.0, 1.0]
    assert LineSims.opened == []


def test_a_scene_without_a_sidecar_or_an_unknown_episode_is_a_data_error(tmp_path, monkeypatch):
    from panovln_cli.sim import base

    monkeypatch.setattr(base, "SimulatorPerScenesDir", LineSims)
    ep = _ep(tmp_path)
    (tmp_path / "s.json").unlink()
    ep.extra[SCENES_DIR_KEY] = str(tmp_path)
    with pytest.raises(DataError) as e:
        gr.goal_room_labels([ep], _samples("9", [0]), _cfg().sim)
    assert "sidecar" in str(e.value) and "goal_room_weight=0" in e.value.fix
    with pytest.raises(DataError, match="unknown"):
        gr.goal_room_labels([ep], _samples("8", [0]), _cfg().sim)


def test_loss_is_bce_over_labelled_items_and_keeps_the_graph():
    logit = torch.tensor([0.0, 2.0, -1.0], requires_grad=True)
    target = torch.tensor([1.0, float("nan"), 0.0])
    want = (np.log(2.0) + np.log1p(np.exp(-1.0))) / 2  # -log σ(0), -log(1 − σ(−1))
    assert float(gr.goal_room_loss(logit, target).detach()) == pytest.approx(want, rel=1e-6)
    none = gr.goal_room_loss(logit, torch.full((3,), float("nan")))
    none.backward()
    assert float(none.detach()) == 0.0 and logit.grad is not None


class _Cache:
    def load(self, key):
        return np.zeros((32, 64, 3), dtype=np.uint8)


def test_head_adds_weighted_bce_to_eq1_and_round_trips(tmp_path):
    cfg = _cfg("policy.goal_room_head=true", "train.goal_room_weight=0.5")
    torch.manual_seed(0)
    policy = PanoVLNPolicy.from_config(cfg)
    net = policy.network
    samples = _samples("9", [0, 4, 8])
    ds = TrainDataset(samples, _Cache(), cfg, goal_room={("s.glb", "9", 0): 0.0, ("s.glb", "9", 8): 1.0})
    items = [ds[i] for i in range(3)]
    assert [it.get("goal_room") for it in items] == [0.0, None, 1.0]
    for it in items:
        it["current"] = np.zeros((64, 128, 3), dtype=np.uint8)
    batch = Collator(net.backbone, cfg.policy)(items)
    assert torch.isnan(batch["goal_room"][1]) and batch["goal_room"][2] == 1.0

    total, stats = make_policy_loss(cfg)(net, batch)
    eq1, _ = policy_loss(net, {k: v for k, v in batch.items() if k != "goal_room"})
    assert float(total.detach()) == pytest.approx(float(eq1.detach()) + 0.5 * stats["goal_room_bce"], rel=1e-5)
    assert stats["goal_room_bce"] > 0 and 0.0 <= stats["goal_room_acc"] <= 1.0
    total.backward()
    assert float(net.goal_room_head.weight.grad.abs().sum()) > 0

    policy.save_pretrained(str(tmp_path / "ckpt"))
    assert (tmp_path / "ckpt" / GOAL_ROOM_FILE).is_file()
    loaded = PanoVLNPolicy.from_pretrained(str(tmp_path / "ckpt"))
    assert torch.equal(loaded.network.goal_room_head.weight, net.goal_room_head.weight)
    assert PanoVLNPolicy.from_config(_cfg()).network.goal_room_head is None  # off by default (the paper)


def test_weight_without_a_head_is_a_config_error():
    with pytest.raises(ConfigError) as e:
        make_policy_loss(_cfg("train.goal_room_weight=1.0"))
    assert e.value.where == "train.goal_room_weight" and "policy.goal_room_head=true" in e.value.fix

"""``train.mirror_augment``: every training state also appears as its mirror image."""

from __future__ import annotations

import numpy as np
import pytest

from panovln_cli.config import load_config
from panovln_cli.errors import ConfigError
from panovln_cli.training.dataset import InMemoryDataset
from panovln_cli.training.mirror_augment import MirrorAugmented, check_mirror_augment, mirror_item


def _item(k: int) -> dict:
    rng = np.random.default_rng(k)
    return {"instruction": f"Turn left, then bear right {k}.", "current": rng.integers(0, 255, (8, 16, 3), np.uint8),
            "history": [rng.integers(0, 255, (4, 8, 3), np.uint8)], "depth": rng.random((8, 16)).astype(np.float32),
            "target": ["left", "forward", "right", "stop"], "goal_room": 1.0, "episode_id": f"e{k}", "step": k}


def test_the_mirror_item_flips_every_image_and_swaps_the_sides():
    item = _item(0)
    m = mirror_item(item)
    assert m["instruction"] == "Turn right, then bear left 0."
    assert m["target"] == ["right", "forward", "left", "stop"]
    np.testing.assert_array_equal(m["current"], item["current"][:, ::-1])
    np.testing.assert_array_equal(m["history"][0], item["history"][0][:, ::-1])
    np.testing.assert_array_equal(m["depth"], item["depth"][:, ::-1])
    assert m["goal_room"] == 1.0 and m["episode_id"] == "e0"  # labels of a mirror are unchanged
    assert item["target"] == ["left", "forward", "right", "stop"]  # the original is untouched
    twice = mirror_item(m)
    assert twice["instruction"] == item["instruction"] and twice["target"] == item["target"]
    np.testing.assert_array_equal(twice["current"], item["current"])


def test_the_augmented_dataset_holds_each_state_then_its_mirror():
    base = InMemoryDataset([_item(k) for k in range(3)])
    aug = MirrorAugmented(base)
    assert len(aug) == 6
    assert aug[1]["instruction"] == base[1]["instruction"]
    assert aug[4]["instruction"] == mirror_item(base[1])["instruction"]
    np.testing.assert_array_equal(aug[4]["current"], base[1]["current"][:, ::-1])
    with pytest.raises(IndexError):
        aug[6]


def test_the_collated_mirror_labels_are_the_swapped_words():
    """Through the real collator: the mirror's labelled tokens are the ids of the swapped action words."""
    pytest.importorskip("torch")
    from panovln_cli.policy.backbone import build_tiny_backbone
    from panovln_cli.training.collator import Collator

    cfg = load_config("smoke/train-tiny").config.policy
    bb = build_tiny_backbone(cfg.backbone, seed=1)
    item = _item(0)
    item.pop("depth")
    item["current"] = np.zeros((cfg.current_erp_size[1], cfg.current_erp_size[0], 3), np.uint8)
    item["history"] = []
    item["target"] = ["left", "right"] + ["forward"] * (cfg.horizon - 2)
    col = Collator(bb, cfg)
    plain, mirrored = col([item]), col([mirror_item(item)])
    lab = lambda b: b["labels"][0][b["labels"][0] != -100].tolist()  # noqa: E731
    words = ["right", "left"] + ["forward"] * (cfg.horizon - 2)
    expected = [t for i, w in enumerate(words) for t in col.vocab.word_ids(w, i)]
    assert lab(mirrored) == expected and lab(plain) != lab(mirrored)


def test_mirror_augment_is_off_by_default_and_refused_with_the_curriculum():
    assert load_config("smoke/train-tiny").config.train.mirror_augment is False
    check_mirror_augment(load_config("smoke/train-tiny", ["train.mirror_augment=true"]).config)
    bad = load_config("smoke/train-tiny", ["train.mirror_augment=true", "train.curriculum_steps=100"]).config
    with pytest.raises(ConfigError) as e:
        check_mirror_augment(bad)
    assert e.value.where == "train.mirror_augment"


def test_the_trainer_runs_on_the_augmented_dataset(tmp_path):
    """Two updates of the tiny policy on states and their mirrors (the batches index all 2n items)."""
    pytest.importorskip("torch")
    from test_tiny_policy import _cfg, _items

    from panovln_cli.policy.model import PanoVLNPolicy
    from panovln_cli.training.api import load_policy_weights, policy_loss
    from panovln_cli.training.collator import Collator
    from panovln_cli.training.trainer import Trainer

    cfg = _cfg().model_copy(update={"train": _cfg().train.model_copy(update={"max_steps": 2, "mirror_augment": True})})
    policy = PanoVLNPolicy.from_config(cfg)
    net = policy.network
    data = MirrorAugmented(InMemoryDataset(_items(4)))
    t = Trainer(model=net, dataset=data, collate=Collator(net.backbone, cfg.policy), loss_fn=policy_loss,
                train_cfg=cfg.train, out=tmp_path, save_model=policy, load_model=load_policy_weights(cfg))
    assert t.steps_per_epoch() == 4  # 8 items in batches of 2
    res = t.run()
    assert res.steps == 2 and all(np.isfinite(res.losses))

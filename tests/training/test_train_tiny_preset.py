"""The tiny CPU training preset: its 30-house train split never contains a val_unseen house."""

from panovln_cli.config import load_config
from panovln_cli.synthetic import episode_params, house_params


def test_train_houses_are_disjoint_from_the_default_val_unseen_houses():
    train = load_config("smoke/train-tiny").config
    default = load_config("base/cpu").config
    assert train.bench.synthetic_dir != default.bench.synthetic_dir  # never rebuilds the default benchmark
    assert train.train.data == ["synthetic:train"] and train.bench.houses_train == 30
    train_seeds = {house_params(train, i, held_out=False)["seed"] for i in range(train.bench.houses_train)}
    unseen = [house_params(default, j, held_out=True) for j in range(default.bench.houses_val_unseen)]
    assert len(train_seeds) == 30 and not train_seeds & {h["seed"] for h in unseen}
    # the first six train houses are the default benchmark's train houses (same generator, same seed)
    assert [house_params(train, i, False) for i in range(6)] == [house_params(default, i, False) for i in range(6)]
    assert episode_params(train) == episode_params(default)


def test_train_tiny_recipe_values():
    c = load_config("smoke/train-tiny").config
    assert (c.policy.tiny, c.policy.horizon, c.policy.observation, c.data.sampling, c.data.stride) == \
        (True, 18, "erp", "decision", 6)
    assert c.policy.tiny_size.linear_attention is False and c.policy.tiny_size.vision_hidden == 64
    assert c.train.effective_batch == c.train.per_device_batch * c.train.grad_accum == 8
    assert c.train.frame_cache_dir is None  # frames go to OUT/frames

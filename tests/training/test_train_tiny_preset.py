"""The tiny CPU training preset: its 30-house train split never contains a val_unseen house."""

from panovln_cli.bench.manifest import episode_params, house_params
from panovln_cli.config import load_config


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


def test_val_dev_houses_are_disjoint_from_train_and_val_unseen_houses():
    """Selection happens on val_dev: its houses come from a third seed stream, never trained or reported on."""
    from panovln_cli.bench.manifest import POOL_VAL_DEV

    train = load_config("smoke/train-tiny").config
    default = load_config("base/cpu").config
    assert default.bench.houses_val_dev == 3 and train.bench.houses_val_dev == 0
    seeds = lambda cfg, n, pool: {house_params(cfg, i, pool)["seed"] for i in range(n)}  # noqa: E731
    dev = seeds(default, default.bench.houses_val_dev, POOL_VAL_DEV)
    assert len(dev) == 3
    assert not dev & seeds(train, train.bench.houses_train, False)
    assert not dev & seeds(default, default.bench.houses_val_unseen, True)
    # a benchmark with another bench.seed shares no house with any of them
    other = load_config("base/cpu", ["bench.seed=1"]).config
    assert not seeds(other, 3, True) & (dev | seeds(train, 30, False) | seeds(default, 3, True))


def test_train_tiny_recipe_values():
    c = load_config("smoke/train-tiny").config
    assert (c.policy.tiny, c.policy.horizon, c.policy.observation, c.data.sampling, c.data.stride) == \
        (True, 18, "erp", "decision", 6)
    assert c.policy.tiny_size.linear_attention is False and c.policy.tiny_size.vision_hidden == 64
    assert c.train.effective_batch == c.train.per_device_batch * c.train.grad_accum == 8
    assert c.train.frame_cache_dir is None  # frames go to OUT/frames

"""Curriculum by route length (train.curriculum_steps): competence, eligible samples, trainer batches, resume."""

import math
from types import SimpleNamespace

import pytest
import torch

from panovln_cli.config.sections.train import TrainConfig
from panovln_cli.training.api import make_curriculum
from panovln_cli.training.curriculum import Curriculum, competence, route_difficulty, route_key
from panovln_cli.training.trainer import Trainer
from training.test_trainer import cpu_cfg
from training.training_toy import ToyData, ToyVLM, collate, loss_fn


def test_competence_by_hand():
    assert competence(0, 100, 0.25) == pytest.approx(0.25)
    # sqrt(50 * (1 - 0.0625) / 100 + 0.0625) = sqrt(0.53125)
    assert competence(50, 100, 0.25) == pytest.approx(math.sqrt(0.53125))
    assert competence(100, 100, 0.25) == 1.0 and competence(500, 100, 0.25) == 1.0
    values = [competence(t, 100, 0.1) for t in range(101)]
    assert values == sorted(values)
    assert competence(3, 0, 0.25) == 1.0  # no curriculum


def _sample(scene, episode):
    return SimpleNamespace(scene_id=scene, episode_id=episode)


def test_route_difficulty_uses_the_source_route():
    lengths = {("s0", "1"): 40, ("s0", "2"): 12, ("s1", "1"): 30}
    samples = [_sample("s0", "1"), _sample("s0", "2@recovery0"), _sample("s1", "1@dagger1"), _sample("s0", "2")]
    assert route_key(samples[1]) == ("s0", "2")
    assert route_difficulty(samples, lengths) == [40, 12, 30, 12]
    with pytest.raises(ValueError, match="scene 's2' episode '7'"):
        route_difficulty([_sample("s2", "7@recovery0")], lengths)


def test_curriculum_draws_only_the_shortest_routes_first():
    difficulty = [10 * (i % 8) for i in range(64)]  # 8 difficulty levels of 8 samples each
    cur = Curriculum(difficulty, steps=20, start=0.25, seed=3)
    assert cur.eligible(0, 4) == 16  # ceil(0.25 * 64)
    early = [i for m in range(2) for i in cur.batch(0, m, 4)]
    assert all(difficulty[i] <= 10 for i in early)  # the 16 easiest: levels 0 and 1
    assert cur.eligible(19, 4) == math.ceil(competence(19, 20, 0.25) * 64)
    assert cur.eligible(20, 4) == 64
    assert cur.batch(5, 1, 4) == cur.batch(5, 1, 4)  # seeded by (step, micro-batch, rank)
    assert cur.batch(5, 1, 4) != cur.batch(5, 0, 4) or cur.batch(6, 1, 4) != cur.batch(5, 1, 4)
    # at least one batch's worth is always open
    assert Curriculum([1, 2, 3, 4, 5, 6, 7, 8], steps=10, start=0.01, seed=0).eligible(0, 4) == 4


def _trainer(tmp, cfg, difficulty):
    torch.manual_seed(0)
    cur = Curriculum(difficulty, cfg.curriculum_steps, cfg.curriculum_start, cfg.seed) if cfg.curriculum_steps else None
    return Trainer(model=ToyVLM(), dataset=ToyData(), collate=collate, loss_fn=loss_fn, train_cfg=cfg, out=tmp,
                   curriculum=cur)


def test_trainer_batches_follow_the_curriculum_then_the_epochs(tmp_path):
    difficulty = list(range(64))  # sample i has difficulty i
    cfg = cpu_cfg(epochs=3.0, curriculum_steps=10, curriculum_start=0.25)
    plain = _trainer(tmp_path / "a", cpu_cfg(epochs=3.0), difficulty)
    t = _trainer(tmp_path / "b", cfg, difficulty)
    per_epoch = len(t.micro_batches(0)) // t.plan.grad_accum
    assert per_epoch == 8  # 64 samples / (4 x 2)
    b0, b1 = t.micro_batches(0), t.micro_batches(1)
    # epoch 0: all 8 steps in the curriculum; step 0 sees only the 16 easiest samples
    assert all(i < 16 for i in b0[0] + b0[1])
    assert max(max(b) for b in b0) < 64 and b0 != plain.micro_batches(0)
    # epoch 1: steps 8, 9 in the curriculum, then the ordinary permutation
    assert b1[4:] == plain.micro_batches(1)[4:] and b1[:4] != plain.micro_batches(1)[:4]
    assert all(i < t.curriculum.eligible(8, 4) for i in b1[0] + b1[1])
    assert t.micro_batches(2) == plain.micro_batches(2)


def test_curriculum_training_resumes_to_the_same_losses(tmp_path):
    difficulty = list(range(64))
    cfg = cpu_cfg(epochs=2.0, save_every=3, curriculum_steps=6)
    full = _trainer(tmp_path / "full", cpu_cfg(epochs=2.0, save_every=100, curriculum_steps=6), difficulty).run()

    class Crash(Exception):
        pass

    def boom(done, total, info):
        if done == 4:
            raise Crash

    part = _trainer(tmp_path / "part", cfg, difficulty)
    part.progress = boom
    with pytest.raises(Crash):
        part.run()
    res = _trainer(tmp_path / "part", cfg, difficulty).run(resume=True)
    assert res.losses == full.losses[3:]


def test_make_curriculum_from_config():
    samples = [_sample("s0", "1"), _sample("s0", "2@recovery0"), _sample("s0", "2")]
    ds = SimpleNamespace(samples=samples, route_lengths={("s0", "1"): 40, ("s0", "2"): 12})
    off = SimpleNamespace(train=TrainConfig())
    assert off.train.curriculum_steps == 0 and make_curriculum(off, ds) is None  # off by default (the paper)
    on = SimpleNamespace(train=TrainConfig(curriculum_steps=100, curriculum_start=0.5))
    cur = make_curriculum(on, ds)
    assert cur.order == [1, 2, 0] and cur.steps == 100
    from panovln_cli.errors import ConfigError

    with pytest.raises(ConfigError, match="trajectory lengths"):
        make_curriculum(on, SimpleNamespace(samples=samples, route_lengths={}))
    with pytest.raises(ConfigError, match="no trajectory length for 1 sample routes"):
        make_curriculum(on, SimpleNamespace(samples=samples, route_lengths={("s0", "1"): 40}))

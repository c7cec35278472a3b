import json

import pytest
import torch

from panovln_cli.config.sections.train import (
    EFFECTIVE_BATCH,
    LANGUAGE_LR,
    MAX_GRAD_NORM,
    TRAIN_SEED,
    VISION_LR,
    WARMUP_RATIO,
    WEIGHT_DECAY,
    TrainConfig,
)
from panovln_cli.training import checkpoint as ckpt
from panovln_cli.training.distributed import shard_indices
from panovln_cli.training.optim import group_of, lr_factor, make_optimizer, param_groups, warmup_steps
from panovln_cli.training.trainer import Trainer, plan_batches
from training.training_toy import ToyData, ToyVLM, collate, loss_fn


def cpu_cfg(**kw):
    base = {"precision": "fp32", "gradient_checkpointing": False, "fused": False, "per_device_batch": 4, "grad_accum": 2,
                "expected_world_size": 1, "effective_batch": 8, "num_workers": 0, "save_every": 3, "log_every": 1,
                "vision_lr": 1e-2, "merger_lr": 3e-2, "projector_lr": 3e-2, "language_lr": 3e-2, "max_steps": None, "epochs": 1.0}
    base.update(kw)
    return TrainConfig(**base)


def test_paper_recipe_defaults():
    c = TrainConfig()
    assert (c.vision_lr, c.language_lr, c.merger_lr, c.projector_lr) == (VISION_LR, LANGUAGE_LR, LANGUAGE_LR, LANGUAGE_LR)
    assert (VISION_LR, LANGUAGE_LR) == (2e-6, 2e-5)
    assert (c.warmup_ratio, c.weight_decay, c.max_grad_norm, c.seed) == (0.03, 0.01, 10.0, 42)
    assert (WARMUP_RATIO, WEIGHT_DECAY, MAX_GRAD_NORM, TRAIN_SEED, EFFECTIVE_BATCH) == (0.03, 0.01, 10.0, 42, 128)
    assert c.schedule == "cosine" and c.precision == "bf16" and c.gradient_checkpointing and c.fused
    assert c.epochs == 1.0 and c.per_device_batch * c.grad_accum * c.expected_world_size == c.effective_batch


def test_param_groups_by_name():
    m = ToyVLM()
    assert group_of("model.visual.blocks.0.attn.qkv.weight") == "vision"
    assert group_of("model.visual.merger.mlp.0.weight") == "merger"
    assert group_of("model.visual.deepstack_merger_list.0.norm.weight") == "merger"
    assert group_of("fusion.fc1.weight") == "projector"
    assert group_of("geometry_encoder.blocks.0.weight") is None
    assert group_of("geometry.aggregator.blocks.0.weight") is None  # PanoVLNModel.geometry
    assert group_of("fusion.norm.weight") == "projector" and group_of("vlm.model.visual.merger.fc.weight") == "merger"
    assert group_of("model.language_model.layers.0.mlp.up_proj.weight") == "language"
    assert group_of("lm_head.weight") == "language"
    groups = param_groups(m.named_parameters(), TrainConfig())
    lr = {(g["group"], g["weight_decay"] > 0): g["lr"] for g in groups}
    assert lr[("vision", True)] == 2e-6 and lr[("merger", True)] == 2e-5 and lr[("language", True)] == 2e-5
    assert lr[("projector", True)] == 2e-5
    names = [n for g in groups for n in g["names"]]
    assert not any("geometry_encoder" in n for n in names)
    assert all(g["weight_decay"] == 0 for g in groups if not any(p.dim() >= 2 for p in g["params"]))
    opt = make_optimizer(m, TrainConfig(), "cpu")
    assert isinstance(opt, torch.optim.AdamW)


def test_cosine_with_warmup():
    assert warmup_steps(1000, 0.03) == 30
    w = 30
    vals = [lr_factor(s, 1000, w) for s in range(1000)]
    assert all(a < b for a, b in zip(vals[:w], vals[1:w]))  # rising warmup
    assert vals[w] == pytest.approx(1.0) and vals[-1] < 1e-4
    assert all(a >= b for a, b in zip(vals[w:], vals[w + 1:]))


def test_effective_batch_plan():
    p = plan_batches(TrainConfig(), 8)
    assert p.effective_batch == 128 and not p.adjusted and "8 processes" in p.message
    p = plan_batches(TrainConfig(), 2)  # 4 x 4 x 2 = 32 -> accumulation 16
    assert p.grad_accum == 16 and p.effective_batch == 128 and p.adjusted
    p = plan_batches(TrainConfig(auto_accum=False), 2)
    assert p.effective_batch == 32 and "WARNING" in p.message


def test_shard_indices_cover_and_agree():
    a = shard_indices(10, epoch=0, seed=1, rank=0, world_size=3)
    b = shard_indices(10, epoch=0, seed=1, rank=1, world_size=3)
    c = shard_indices(10, epoch=0, seed=1, rank=2, world_size=3)
    assert len(a) == len(b) == len(c) == 4 and set(a + b + c) == set(range(10))
    assert shard_indices(10, epoch=1, seed=1) != shard_indices(10, epoch=0, seed=1)
    assert shard_indices(10, epoch=0, seed=1) == shard_indices(10, epoch=0, seed=1)


def _train(tmp, cfg, resume=False):
    torch.manual_seed(0)
    model = ToyVLM()
    t = Trainer(model=model, dataset=ToyData(), collate=collate, loss_fn=loss_fn, train_cfg=cfg, out=tmp)
    return t.run(resume=resume), model


def test_loss_decreases_and_checkpoints(tmp_path):
    res, model = _train(tmp_path, cpu_cfg(epochs=6.0, save_every=100))
    assert res.total_steps == 6 * 8 and res.steps == res.total_steps
    first, last = sum(res.losses[:4]) / 4, sum(res.losses[-4:]) / 4
    assert last < 0.6 * first
    assert ckpt.latest_checkpoint(tmp_path).name == "step-000048"
    assert (tmp_path / "final" / "model.safetensors").is_file()
    recs = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    assert recs[0]["event"] == "start" and recs[0]["effective_batch"] == 8 and recs[-1]["event"] == "end"
    # geometry encoder stayed frozen
    fresh = ToyVLM.__new__(ToyVLM)
    torch.manual_seed(0)
    fresh = ToyVLM()
    assert torch.equal(fresh.geometry_encoder.weight, model.geometry_encoder.weight)
    assert not torch.equal(fresh.lm_head.weight, model.lm_head.weight)


def test_resume_reproduces_loss_sequence(tmp_path):
    full, m_full = _train(tmp_path / "full", cpu_cfg(epochs=2.0, save_every=100))
    # interrupted run: stop after 5 steps (checkpoint at 3 and 5), then resume to the end
    cfg = cpu_cfg(epochs=2.0, save_every=3)
    torch.manual_seed(0)
    model = ToyVLM()
    t = Trainer(model=model, dataset=ToyData(), collate=collate, loss_fn=loss_fn, train_cfg=cfg,
                out=tmp_path / "part")
    # simulate a crash after step 4: a progress callback that raises
    class Crash(Exception):
        pass

    def boom(done, total, info):
        if done == 4:
            raise Crash

    t.progress = boom
    with pytest.raises(Crash):
        t.run()
    assert ckpt.latest_checkpoint(tmp_path / "part").name == "step-000003"
    res, m_res = _train(tmp_path / "part", cfg, resume=True)
    assert res.losses == full.losses[3:]
    for (n, a), (_, b) in zip(m_full.state_dict().items(), m_res.state_dict().items()):
        assert torch.equal(a, b), n

"""The trainer's tracker hook: train.tracker logs loss, learning rates and throughput (rank 0)."""

from __future__ import annotations

import json

import pytest
import torch

from panovln_cli.config.sections.train import TrainConfig
from panovln_cli.training.trainer import Trainer
from training.training_toy import ToyData, ToyVLM, collate, loss_fn


def _cfg(**kw):
    return TrainConfig(precision="fp32", gradient_checkpointing=False, fused=False, per_device_batch=4, grad_accum=1,
                       expected_world_size=1, effective_batch=4, num_workers=0, save_every=100, log_every=1,
                       max_steps=4, **kw)


@pytest.mark.parametrize("kw", [{"tracker": "tensorboard"}, {"tensorboard": True}])
def test_tensorboard_tracker_logs_loss_lr_throughput(tmp_path, kw):
    pytest.importorskip("tensorboard")
    from test_tracking import tb_scalars

    torch.manual_seed(0)
    res = Trainer(model=ToyVLM(), dataset=ToyData(), collate=collate, loss_fn=loss_fn, train_cfg=_cfg(**kw),
                  out=tmp_path).run()
    s = tb_scalars(tmp_path / "tensorboard")
    assert [st for st, _ in s["train/loss"]] == [1, 2, 3, 4]
    assert [v for _, v in s["train/loss"]] == pytest.approx(res.losses)
    assert {"train/lr/vision", "train/lr/language", "train/grad_norm", "train/samples_per_s"} <= set(s)
    assert "summary/train/samples_per_s" in s
    assert json.loads((tmp_path / "tracker.json").read_text())["tracker"] == "tensorboard"


def test_no_tracker_by_default(tmp_path):
    Trainer(model=ToyVLM(), dataset=ToyData(), collate=collate, loss_fn=loss_fn, train_cfg=_cfg(),
            out=tmp_path).run()
    assert not (tmp_path / "tracker.json").exists() and not (tmp_path / "tensorboard").exists()

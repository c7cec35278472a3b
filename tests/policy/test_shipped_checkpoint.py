"""The tiny checkpoint the source tree ships (``checkpoints/tiny-synthetic``) loads and plans."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from panovln_cli.actions import ACTIONS
from panovln_cli.policy.base import ListHistory, PolicyInput

SHIPPED = Path(__file__).resolve().parents[2] / "checkpoints" / "tiny-synthetic"


@pytest.fixture(scope="module")
def policy():
    from panovln_cli.policy.model import PanoVLNPolicy

    return PanoVLNPolicy.from_pretrained(str(SHIPPED))


def test_shipped_checkpoint_is_the_documented_model(policy):
    cfg = policy.cfg
    assert cfg.tiny and cfg.backbone == "qwen3_5" and cfg.horizon == 18 and cfg.observation == "erp"
    assert (cfg.tiny_size.text_hidden, cfg.tiny_size.text_layers, cfg.tiny_size.text_head_dim) == (64, 2, 64)
    assert cfg.geometry.encoder == "none" and cfg.history_max_frames == 4
    n = sum(p.numel() for p in policy.network.parameters())
    assert n == 477_760  # as its README says
    assert "477,760" in (SHIPPED / "README.md").read_text()


def test_shipped_checkpoint_plans_h_actions(policy):
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (128, 256, 3), dtype=np.uint8) for _ in range(9)]
    plan = policy.plan(PolicyInput("Turn right, then walk into the kitchen and stop by the red table.", 8,
                                   frames[-1], ListHistory(frames), episode_id="shipped"))
    assert len(plan.actions) == 18 and set(plan.actions) <= set(ACTIONS)
    assert plan.q.shape == (18, 4) and np.allclose(plan.q.sum(axis=1), 1.0)

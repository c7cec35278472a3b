"""The tiny checkpoints the source tree ships load and plan: ``checkpoints/tiny-synthetic-depth`` (what
``panovln eval`` runs by default; reads the simulator's depth) and ``checkpoints/tiny-synthetic`` (RGB
only, what the robot server tests serve)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from panovln_cli.actions import ACTIONS
from panovln_cli.policy.base import ListHistory, PolicyInput
from panovln_cli.policy.shipped import SHIPPED_CHECKPOINT

ROOT = Path(__file__).resolve().parents[2]
RGB = ROOT / "checkpoints" / "tiny-synthetic"
DEPTH = ROOT / SHIPPED_CHECKPOINT


def _load(path: Path):
    from panovln_cli.policy.model import PanoVLNPolicy

    return PanoVLNPolicy.from_pretrained(str(path))


@pytest.fixture(scope="module")
def policy():
    return _load(RGB)


@pytest.fixture(scope="module")
def depth_policy():
    return _load(DEPTH)


def _readme_parameters(path: Path) -> int:
    m = re.search(r"([\d,]+) parameters", (path / "README.md").read_text())
    assert m, f"{path}/README.md states no parameter count"
    return int(m.group(1).replace(",", ""))


def test_shipped_checkpoint_is_the_documented_model(policy):
    cfg = policy.cfg
    assert cfg.tiny and cfg.backbone == "qwen3_5" and cfg.horizon == 18 and cfg.observation == "erp"
    assert (cfg.tiny_size.text_hidden, cfg.tiny_size.text_layers, cfg.tiny_size.text_head_dim) == (64, 2, 64)
    assert cfg.geometry.encoder == "none" and cfg.history_max_frames == 4
    n = sum(p.numel() for p in policy.network.parameters())
    assert n == 477_760 == _readme_parameters(RGB)  # as its README says
    assert not policy.needs_depth


def test_default_checkpoint_is_the_documented_depth_navigator(depth_policy):
    cfg = depth_policy.cfg
    assert SHIPPED_CHECKPOINT == "checkpoints/tiny-synthetic-depth"
    assert cfg.tiny and cfg.backbone == "qwen3_5" and cfg.horizon == 18 and cfg.observation == "erp"
    assert cfg.geometry.encoder == "depth" and cfg.geometry.positional and cfg.geometry.alpha == 0.2
    assert depth_policy.needs_depth and depth_policy.network.fusion is not None
    n = sum(p.numel() for p in depth_policy.network.parameters())
    assert n == _readme_parameters(DEPTH)
    size = sum(f.stat().st_size for f in DEPTH.iterdir() if f.is_file())
    assert size < 8 * 2**20  # "a few MB"


def _input(rng, depth=None) -> PolicyInput:
    frames = [rng.integers(0, 255, (128, 256, 3), dtype=np.uint8) for _ in range(9)]
    return PolicyInput("Turn right, then walk into the kitchen and stop by the red table.", 8,
                       frames[-1], ListHistory(frames), episode_id="shipped", depth=depth)


def test_shipped_checkpoint_plans_h_actions(policy):
    plan = policy.plan(_input(np.random.default_rng(0)))
    assert len(plan.actions) == 18 and set(plan.actions) <= set(ACTIONS)
    assert plan.q.shape == (18, 4) and np.allclose(plan.q.sum(axis=1), 1.0)


def test_default_checkpoint_plans_from_rgb_and_depth(depth_policy):
    rng = np.random.default_rng(0)
    near = np.full((128, 256), 0.6, dtype=np.float32)  # a wall all around
    far = np.full((128, 256), 8.0, dtype=np.float32)
    a = depth_policy.plan(_input(rng, near))
    depth_policy.reset()
    b = depth_policy.plan(_input(np.random.default_rng(0), far))
    for plan in (a, b):
        assert len(plan.actions) == 18 and set(plan.actions) <= set(ACTIONS)
        assert plan.q.shape == (18, 4) and np.allclose(plan.q.sum(axis=1), 1.0)
    assert not np.allclose(a.q, b.q)  # the depth reaches the plan


def test_shipped_stop_verifier_has_a_goal_room_head_and_vetoes_through_the_navigator():
    from panovln_cli.config import load_config
    from panovln_cli.policy.model import PanoVLNPolicy
    from panovln_cli.policy.shipped import SHIPPED_VERIFIER, SHIPPED_VERIFIER_THRESHOLD

    ver_dir = ROOT / SHIPPED_VERIFIER
    ver = _load(ver_dir)
    assert ver.network.goal_room_head is not None and ver.cfg.geometry.encoder == "depth"
    assert sum(f.stat().st_size for f in ver_dir.iterdir() if f.is_file()) < 8 * 2**20
    runtime = load_config("base/cpu", [f"policy.stop_verifier={ver_dir}",
                                       f"policy.stop_verifier_threshold={SHIPPED_VERIFIER_THRESHOLD}"]).config.policy
    nav = PanoVLNPolicy.from_pretrained(str(DEPTH), runtime=runtime)
    assert nav.verifier is not None and nav.cfg.stop_verifier_threshold == 0.9
    rng = np.random.default_rng(0)
    plan = nav.plan(_input(rng, depth=np.full((128, 256), 2.0, dtype=np.float32)))
    assert 0.0 <= plan.info["goal_room_p"] <= 1.0 and len(plan.actions) == 18
    if plan.info["goal_room_p"] < 0.9:
        assert "stop" not in plan.actions

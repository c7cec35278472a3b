"""The ``depth`` geometry encoder: simulator range → patch features → the paper's fusion on the current tokens."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config import load_config
from panovln_cli.errors import DataError
from panovln_cli.policy.base import ListHistory, PolicyInput, make_policy
from panovln_cli.policy.geometry import (
    DEPTH_MAX_M,
    DEPTH_PATCH,
    DEPTH_SUBCELLS,
    DepthPatchEncoder,
    build_geometry_encoder,
    depth_input,
)
from panovln_cli.policy.model import FUSION_FILE, PanoVLNPolicy, torch_threads

DEPTH_SET = ["policy.geometry.encoder=depth", "policy.geometry.input_size=[256,128]",
             "policy.geometry.fusion_hidden=32"]


def _cfg(*extra):
    return load_config("base/cpu", [*DEPTH_SET, *extra]).config


def test_features_are_pooled_log_ranges_on_a_16px_grid():
    enc = DepthPatchEncoder((256, 128))
    d = np.full((128, 256), 3.0, np.float32)
    d[:16, :16] = 1.0  # one patch nearer
    d[20, 40] = np.inf  # a ray that hit nothing clamps to the maximum range
    g = enc.encode(d)
    assert tuple(g.shape) == (1, DEPTH_SUBCELLS ** 2 + 1, 128 // DEPTH_PATCH, 256 // DEPTH_PATCH)
    assert torch.allclose(g[0, :16, 0, 0], torch.full((16,), float(np.log1p(1.0))))
    assert torch.allclose(g[0, :16, 3, 5], torch.full((16,), float(np.log1p(3.0))))
    assert torch.all(g[0, 16] == 1.0)  # constant channel: RMSNorm keeps the absolute range
    cell = g[0, :16, 1, 2].view(4, 4)  # the patch holding the inf ray: its sub-cell (1, 2) is farther
    assert cell[1, 2] > cell[0, 0] and np.isfinite(cell.numpy()).all()
    assert depth_input(np.full((60, 120), 100.0), (256, 128)).max() == DEPTH_MAX_M
    assert not list(enc.parameters())  # fixed featuriser; the fusion MLP is the trainable part
    with pytest.raises(DataError):
        enc.encode(np.zeros((8, 16, 3), np.uint8))  # RGB is refused


def test_build_from_config_and_fusion_shapes():
    cfg = _cfg()
    enc = build_geometry_encoder(cfg.policy.geometry)
    assert isinstance(enc, DepthPatchEncoder) and enc.grid_size == (8, 16)
    with torch_threads(1):
        pol = make_policy("panovln", cfg)
    net = pol.network
    assert pol.needs_depth and net.uses_geometry and net.fusion.in_dim == 4 * enc.feature_dim
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (120, 240, 3), dtype=np.uint8) for _ in range(3)]
    depth = rng.uniform(0.3, 8.0, (120, 240)).astype(np.float32)
    from panovln_cli.policy.inputs import build_call_inputs

    call = build_call_inputs(net.backbone, cfg.policy, "go", frames[-1], frames[:2], [0, 1],
                             geometry_cfg=cfg.policy.geometry, depth=depth)
    assert call.geometry_input.shape == (128, 256) and call.geometry_input.dtype == np.float32
    feats = net.encode_each([call.images[-1]])[0]
    grid = net.geometry_grids(call.geometry_input[None])[0]
    fused = net.fuse(feats, grid, call.current_rows, call.current_cols, call.lat_top, call.lat_bottom)
    assert fused.merged.shape == feats.merged.shape == (call.current_rows * call.current_cols, net.backbone.hidden_size)
    assert not torch.allclose(fused.merged, feats.merged)  # the residual reaches the current tokens
    inp = PolicyInput("go", 2, frames[-1], ListHistory(frames), episode_id="e", depth=depth)
    with torch_threads(1):
        plan = pol.plan(inp)
        with pytest.raises(DataError, match="depth"):
            pol.plan(PolicyInput("go", 2, frames[-1], ListHistory(frames), episode_id="e2"))
    assert len(plan.actions) == 18


def test_checkpoint_round_trip_keeps_the_fusion_and_the_answers(tmp_path):
    cfg = _cfg()
    with torch_threads(1):
        pol = make_policy("panovln", cfg)
        rng = np.random.default_rng(1)
        frames = [rng.integers(0, 255, (120, 240, 3), dtype=np.uint8) for _ in range(2)]
        depth = rng.uniform(0.3, 8.0, (120, 240)).astype(np.float32)
        a = pol.plan(PolicyInput("go", 1, frames[-1], ListHistory(frames), episode_id="e", depth=depth))
        pol.save_pretrained(str(tmp_path / "ck"))
        assert (tmp_path / "ck" / FUSION_FILE).is_file()
        back = PanoVLNPolicy.from_pretrained(str(tmp_path / "ck"))
        b = back.plan(PolicyInput("go", 1, frames[-1], ListHistory(frames), episode_id="e", depth=depth))
    assert back.cfg.geometry.encoder == "depth" and back.needs_depth
    assert a.actions == b.actions and np.allclose(a.q, b.q, atol=1e-6)


def test_positional_depth_features_carry_each_patch_centre_and_reach_the_fusion(tmp_path):
    from panovln_cli.policy.geometry import DEPTH_POSITION_CHANNELS, patch_positions

    enc = DepthPatchEncoder((256, 128), positional=True)
    plain = DepthPatchEncoder((256, 128))
    assert enc.feature_dim == plain.feature_dim + DEPTH_POSITION_CHANNELS
    d = np.random.default_rng(0).uniform(0.5, 6.0, (128, 256)).astype(np.float32)
    g, p = enc.encode(d), plain.encode(d)
    assert torch.equal(g[:, : plain.feature_dim], p)  # the depth channels are unchanged
    pos = g[0, plain.feature_dim:]
    h, w = pos.shape[1:]
    lon0 = (0.5 / w - 0.5) * 2 * np.pi  # first column's centre: just right of -180°
    assert pos[0, 0, 0].item() == pytest.approx(np.sin(lon0), abs=1e-6)
    assert pos[1, 0, 0].item() == pytest.approx(np.cos(lon0), abs=1e-6)
    assert pos[2, 0, 0].item() == pytest.approx(np.sin((0.5 - 0.5 / h) * np.pi), abs=1e-6)  # top row: north
    assert torch.allclose(pos[:, 3, 5], pos[:, 3, 5] * 0 + patch_positions(h, w)[:, 3, 5])
    assert not torch.allclose(pos[:, :, 0], pos[:, :, w // 2])  # behind and ahead differ
    cfg = _cfg("policy.geometry.positional=true")
    with torch_threads(1):
        pol = make_policy("panovln", cfg)
        assert pol.network.fusion.in_dim == 4 * enc.feature_dim
        pol.save_pretrained(str(tmp_path / "ck"))
        back = PanoVLNPolicy.from_pretrained(str(tmp_path / "ck"))
    assert back.cfg.geometry.positional and back.network.geometry.feature_dim == enc.feature_dim

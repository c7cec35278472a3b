"""Pretraining the tiny PanoVGGT on RGB → range panoramas, and the policy fusing the result frozen."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config import load_config
from panovln_cli.config.sections.geometry_pretrain import GeometryPretrainConfig
from panovln_cli.config.sections.policy import GeometryConfig
from panovln_cli.errors import ConfigError
from panovln_cli.policy.geometry import DEPTH_MAX_M, PanoVGGTEncoder, build_geometry_encoder
from panovln_cli.policy.panovggt import PanoVGGTConfig, load_panovggt
from panovln_cli.sim.base import Observation
from panovln_cli.training import geometry_data
from panovln_cli.training import geometry_pretrain as gp

SMALL = PanoVGGTConfig.tiny().with_image_size(28, 56)  # a 2×4 grid: fast


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _pairs(n=4, h=28, w=56, seed=0) -> gp.DepthPairs:
    """Structured toy panoramas: range grows with the row, the colour encodes it."""
    rng = np.random.default_rng(seed)
    rows = np.linspace(1.0, 6.0, h, dtype=np.float32)[None, :, None]
    depth = np.broadcast_to(rows, (n, h, w)) * rng.uniform(0.7, 1.4, (n, 1, 1)).astype(np.float32)
    rgb = np.clip(depth[..., None] * 40 + rng.integers(0, 20, (n, h, w, 3)), 0, 255).astype(np.uint8)
    return gp.DepthPairs(rgb, np.ascontiguousarray(depth), np.asarray([f"h{i % 2}" for i in range(n)]),
                         np.zeros((n, 4)))


def _recipe(**kw) -> GeometryPretrainConfig:
    base = {"steps": 40, "batch": 4, "lr": 3e-3, "augment": False, "save_every": 1000, "log_every": 10}
    return GeometryPretrainConfig(**{**base, **kw})


def test_depth_head_reassembles_patches_into_the_image():
    torch.manual_seed(0)
    model = gp.build_depth_model(SMALL, init_log_depth=1.0)
    x = torch.rand(2, 3, 28, 56)
    assert gp.predict_log_depth(model, x).shape == (2, 28, 56)
    full = gp.build_depth_model(PanoVGGTConfig.tiny())
    assert gp.predict_log_depth(full, torch.rand(1, 3, 126, 252)).shape == (1, 126, 252)
    with torch.no_grad():  # a head that writes pixel k of every patch as k
        model["depth_head"].proj.weight.zero_()
        model["depth_head"].proj.bias.copy_(torch.arange(196.0))
    out = gp.predict_log_depth(model, x)
    patch = torch.arange(196.0).view(14, 14)
    assert torch.equal(out[0, :14, :14], patch) and torch.equal(out[1, 14:, 42:], patch)
    assert sorted(k.split(".")[0] for k in model.state_dict()) == sorted(
        ["aggregator"] * len(model["aggregator"].state_dict()) + ["depth_head"] * 4)


def test_depth_metrics_exact_values():
    gt = np.array([[1.0, 2.0], [4.0, 8.0]])
    pred = np.array([[1.0, 2.5], [2.0, 8.0]])
    m = gp.depth_metrics(pred, gt)
    assert m["abs_rel"] == pytest.approx((0 + 0.25 + 0.5 + 0) / 4)
    assert m["rmse_m"] == pytest.approx(math.sqrt((0.25 + 4.0) / 4))
    assert m["delta1"] == pytest.approx(0.5)  # ratios 1, 1.25 (not < 1.25), 2, 1
    two = gp.depth_metrics(np.stack([pred, gt]), np.stack([gt, gt]))  # per image, then the mean
    assert two["rmse_m"] == pytest.approx(math.sqrt(4.25 / 4) / 2) and two["delta1"] == pytest.approx(0.75)
    masked = gp.depth_metrics(np.array([[3.0, 1.0]]), np.array([[0.0, 2.0]]))  # gt 0 = no measurement
    assert masked == {"abs_rel": 0.5, "rmse_m": 1.0, "delta1": 0.0}


def test_evaluate_depth_model_and_baselines():
    train, val = _pairs(6, seed=1), _pairs(3, seed=2)
    model = gp.build_depth_model(SMALL)
    with torch.no_grad():  # a constant 2 m predictor
        model["depth_head"].proj.weight.zero_()
        model["depth_head"].proj.bias.fill_(math.log(2.0))
    res = gp.evaluate_depth(model, val, reference=train, batch_size=2)
    assert res["samples"] == 3 and res["houses"] == ["h0", "h1"]
    expect = gp.depth_metrics(np.full_like(val.depth, 2.0), val.depth)
    assert res["model"] == pytest.approx(expect, rel=1e-5)
    med = float(np.median(train.depth))
    assert res["constant_median"]["value_m"] == pytest.approx(med)
    assert res["constant_median"]["abs_rel"] == pytest.approx(
        gp.depth_metrics(np.full_like(val.depth, med), val.depth)["abs_rel"])
    # the depth here is a function of the row up to a per-image scale: the row prior beats a constant
    assert res["row_median"]["abs_rel"] < res["constant_median"]["abs_rel"]


def test_a_few_steps_reduce_the_loss_and_resume_is_exact(tmp_path):
    pairs = _pairs(4)
    torch.manual_seed(0)
    model = gp.build_depth_model(SMALL, init_log_depth=float(gp.log_depth(pairs.depth).mean()))
    state = gp.train_depth_model(model, pairs, _recipe(), tmp_path / "a")
    losses = state["losses"]
    assert len(losses) == 40 and np.mean(losses[-5:]) < 0.7 * np.mean(losses[:5])
    assert (tmp_path / "a" / gp.CHECKPOINT_FILE).is_file()

    recipe = _recipe(steps=6, save_every=3, log_every=1, augment=True)
    torch.manual_seed(0)
    straight = gp.build_depth_model(SMALL)
    gp.train_depth_model(straight, pairs, recipe, tmp_path / "b", key="k")

    class Stop(Exception):
        pass

    def stop_at_3(done, total, msg):
        if done == 3:
            raise Stop

    torch.manual_seed(0)
    first = gp.build_depth_model(SMALL)
    with pytest.raises(Stop):
        gp.train_depth_model(first, pairs, recipe, tmp_path / "c", key="k", progress=stop_at_3)
    resumed = gp.build_depth_model(SMALL)
    st = gp.train_depth_model(resumed, pairs, recipe, tmp_path / "c", key="k", resume=True)
    assert len(st["losses"]) == 6
    for (k, a), b in zip(straight.state_dict().items(), resumed.state_dict().values()):
        assert torch.equal(a, b), k
    with pytest.raises(ConfigError, match="other settings"):
        gp.train_depth_model(gp.build_depth_model(SMALL), pairs, recipe, tmp_path / "c", key="other", resume=True)


@pytest.fixture(scope="module")
def encoder_file(tmp_path_factory):
    torch.manual_seed(3)
    model = gp.build_depth_model(PanoVGGTConfig.tiny())
    with torch.no_grad():  # non-trivial positional MLP scale (it starts at 0)
        model["aggregator"].alpha_pos.fill_(0.7)
    path = tmp_path_factory.mktemp("enc") / gp.weights_name()
    gp.save_depth_model(model, path, PanoVGGTConfig.tiny())
    return model, path


def test_saved_encoder_loads_into_panovggt_loader(encoder_file):
    model, path = encoder_file
    agg, report = load_panovggt(str(path), PanoVGGTConfig.tiny())
    assert report.loaded == len(model["aggregator"].state_dict()) and not report.unexpected
    assert report.unused and all(k.startswith("depth_head.") for k in report.unused)
    x = torch.rand(2, 1, 3, 126, 252)
    with torch.no_grad():
        assert torch.equal(agg(x), model["aggregator"](x))
    again = gp.load_depth_model(path)  # its own config from the file's metadata
    img = torch.rand(1, 3, 126, 252)
    with torch.no_grad():
        assert torch.equal(gp.predict_log_depth(again, img), gp.predict_log_depth(model, img))


def test_geometry_encoder_loads_it_frozen(encoder_file):
    model, path = encoder_file
    enc = build_geometry_encoder(GeometryConfig(encoder="panovggt", tiny=True, input_size=(252, 126),
                                                checkpoint=str(path)))
    assert isinstance(enc, PanoVGGTEncoder) and enc.load_report is not None
    assert not any(p.requires_grad for p in enc.parameters()) and not enc.training
    erp = np.random.default_rng(0).integers(0, 256, (240, 480, 3), dtype=np.uint8)
    with torch.no_grad():
        expect = model["aggregator"].feature_grid(enc.preprocess(erp))
    assert torch.allclose(enc.encode(erp), expect, atol=1e-6)


def _frames(n, seed=0, h=120):
    rng = np.random.default_rng(seed)
    return [rng.integers(0, 255, (h, 2 * h, 3), dtype=np.uint8) for _ in range(n)]


def test_policy_fuses_the_pretrained_encoder_and_keeps_the_reference(encoder_file, tmp_path):
    from panovln_cli.policy.base import ListHistory, PolicyInput
    from panovln_cli.policy.inputs import build_call_inputs
    from panovln_cli.policy.model import GEOMETRY_FILE, POLICY_FILE, PanoVLNPolicy

    model, path = encoder_file
    cfg = load_config("base/cpu", ["policy.geometry.encoder=panovggt", "policy.geometry.tiny=true",
                                   f"policy.geometry.checkpoint={path}", "policy.geometry.fusion_hidden=32"]).config
    policy = PanoVLNPolicy.from_config(cfg)
    net = policy.network
    assert net.uses_geometry and not any(p.requires_grad for p in net.geometry.parameters())
    for a, b in zip(net.geometry.aggregator.state_dict().values(), model["aggregator"].state_dict().values()):
        assert torch.equal(a, b)
    frames = _frames(4, seed=5)
    call = build_call_inputs(net.backbone, policy.cfg, "go", frames[3], frames[:3], [0, 1, 2],
                             geometry_cfg=policy.cfg.geometry)
    with torch.no_grad():
        feats = net.encode_each(call.images)
        grids = net.geometry_grids(call.geometry_input[None])
        fused = net.fuse_current(feats, [len(feats) - 1], grids,
                                 [(call.current_rows, call.current_cols, call.lat_top, call.lat_bottom)])
    assert grids.shape[1:] == (64, 9, 18)
    assert [f.num_tokens for f in fused] == [f.num_tokens for f in feats]
    assert torch.equal(fused[0].merged, feats[0].merged)  # history untouched
    assert fused[-1].merged.shape == feats[-1].merged.shape
    assert (fused[-1].merged - feats[-1].merged).abs().sum(-1).gt(0).all()

    def inp(step):
        return PolicyInput("walk to the kitchen", step, frames[step], ListHistory(frames[: step + 1]), episode_id="e")

    policy.reset("e")
    plan = policy.plan(inp(3))
    assert len(plan.actions) == policy.horizon
    ckpt = tmp_path / "policy"
    policy.save_pretrained(str(ckpt))
    assert not (ckpt / GEOMETRY_FILE).exists()  # a pretrained encoder is referenced, not copied
    saved = json.loads((ckpt / POLICY_FILE).read_text())
    assert saved["policy"]["geometry"]["checkpoint"] == str(path) and saved["geometry_weights"] is None
    loaded = PanoVLNPolicy.from_pretrained(str(ckpt))
    loaded.reset("e")
    policy.reset("e")
    a, b = policy.plan(inp(3)), loaded.plan(inp(3))
    assert a.actions == b.actions and np.array_equal(a.q, b.q)


class FakeSim:
    """Renders a panorama whose colour and range depend on the pose (no scene files)."""

    def __init__(self, *_, **__):
        self.scene = None
        self.closed = False

    def load_scene(self, scene_id):
        self.scene = scene_id

    def sample_navigable_point(self, rng):
        return np.array([rng.uniform(-2, 2), 0.0, rng.uniform(-2, 2)])

    def render_erp(self, height=None, *, depth=True, state=None):
        h = int(height)
        lon = np.linspace(-math.pi, math.pi, 2 * h, endpoint=False)
        rng = 2.0 + np.cos(lon + state.heading)[None, :] + 0.1 * np.arange(h)[:, None] + abs(state.position[0])
        d = np.broadcast_to(rng, (h, 2 * h)).astype(np.float32).copy()
        d[0] = np.inf  # nothing hit straight up
        rgb = np.clip(np.stack([d * 30] * 3, -1), 0, 255).astype(np.uint8)
        return Observation(rgb=rgb, depth=d)

    def close(self):
        self.closed = True


@pytest.fixture
def fake_sim(monkeypatch):
    monkeypatch.setattr("panovln_cli.sim.base.make_simulator", lambda *a, **k: FakeSim())


def test_render_pairs_seeded_resized_and_cached(fake_sim, tmp_path):
    sim_cfg = load_config("base/cpu").config.sim
    scenes = [("h0", "synthetic/h0.glb"), ("h1", "synthetic/h1.glb")]
    kw = {"size": (56, 28), "height": 40, "seed": 3}
    a = geometry_data.render_pairs(sim_cfg, tmp_path, scenes, 3, **kw)
    assert a.rgb.shape == (6, 28, 56, 3) and a.rgb.dtype == np.uint8
    assert a.depth.shape == (6, 28, 56) and a.depth.dtype == np.float32
    assert a.depth.max() <= DEPTH_MAX_M and np.isfinite(a.depth).all()
    assert list(a.house) == ["h0"] * 3 + ["h1"] * 3 and a.pose.shape == (6, 4)
    b = geometry_data.render_pairs(sim_cfg, tmp_path, scenes, 3, **kw)
    assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)
    c = geometry_data.render_pairs(sim_cfg, tmp_path, scenes, 3, pool=1, **kw)
    assert not np.array_equal(a.pose, c.pose)
    calls = []

    def make():
        calls.append(1)
        return a

    path = tmp_path / "data" / "train.npz"
    first = geometry_data.cached_pairs(path, "k1", make)
    again = geometry_data.cached_pairs(path, "k1", make)
    assert len(calls) == 1 and np.array_equal(again.depth, first.depth) and np.array_equal(again.rgb, first.rgb)
    geometry_data.cached_pairs(path, "k2", make)
    assert len(calls) == 2


def test_the_whole_job_writes_encoder_and_metrics(fake_sim, monkeypatch, tmp_path, run_cli, capsys):
    def houses(cfg, split, bench=None, progress=None):
        names = ["h0", "h1"] if split == "train" else ["v0"]
        return tmp_path, [(n, f"synthetic/{n}.glb") for n in names], "hash"

    monkeypatch.setattr(geometry_data, "benchmark_houses", houses)
    out = tmp_path / "run"
    args = ["train", "--geometry-pretrain", "-c", "base/cpu", "--out", str(out), "--max-steps", "4",
            "--set", "policy.geometry.input_size=[56, 28]", "--set", "sim.erp_height=32",
            "--set", "geometry_pretrain.train_samples_per_house=3", "--set", "geometry_pretrain.val_samples_per_house=2",
            "--set", "geometry_pretrain.batch=2"]
    assert run_cli(*args) == 0
    text = capsys.readouterr().out
    assert "AbsRel" in text and "constant-median baseline" in text and "policy.geometry.checkpoint=" in text
    m = json.loads((out / gp.METRICS_FILE).read_text())
    assert m["train"] == {**m["train"], "houses": 2, "samples": 6, "steps": 4}
    assert m["val_dev"]["samples"] == 2 and m["val_dev"]["houses"] == ["v0"]
    for k in ("model", "constant_median", "row_median"):
        assert set(m["val_dev"][k]) >= {"abs_rel", "rmse_m", "delta1"}
    assert m["config"]["steps"] == 4 and m["wall_time_s"]["total"] > 0
    assert (out / "config.resolved.yaml").is_file() and (out / "data" / "train.npz").is_file()
    agg, _ = load_panovggt(str(out / gp.weights_name()), PanoVGGTConfig.tiny())
    assert agg.config.image_size == (126, 252)
    # resume: nothing left to train, same encoder; other settings are refused (exit 2)
    before = (out / gp.weights_name()).read_bytes()
    assert run_cli(*args, "--resume") == 0
    assert (out / gp.weights_name()).read_bytes() == before
    assert run_cli(*args, "--resume", "--set", "geometry_pretrain.lr=0.5") == 2
    assert run_cli("train", "--geometry-pretrain", "--dagger", "1") == 2


def test_the_shipped_tiny_panovggt_loads_frozen_and_the_preset_points_at_it():
    from pathlib import Path

    from panovln_cli.config import load_config
    from panovln_cli.policy.geometry import build_geometry_encoder

    cfg = load_config("smoke/train-tiny-panovggt").config
    path = Path(cfg.policy.geometry.checkpoint)
    if not path.is_file():  # relative to the source tree
        path = Path(__file__).resolve().parents[2] / path
    assert path.is_file(), path
    enc = build_geometry_encoder(cfg.policy.geometry.model_copy(update={"checkpoint": str(path)}))
    assert enc.grid_size == (9, 18) and enc.feature_dim == 64
    assert not any(p.requires_grad for p in enc.parameters())
    assert enc.load_report is not None and enc.load_report.loaded > 0

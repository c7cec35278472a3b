"""``policy.geometry.range_from_rgb``: the depth encoder fed by a frozen RGB → range network instead of the
simulator's depth, so a depth-trained policy runs on RGB alone (robots)."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config import load_config
from panovln_cli.errors import ConfigError, DataError
from panovln_cli.policy.base import ListHistory, PolicyInput, make_policy
from panovln_cli.policy.geometry import DEPTH_MAX_M, DepthPatchEncoder, build_geometry_encoder
from panovln_cli.policy.model import PanoVLNPolicy, checkpoint_policy_config, torch_threads
from panovln_cli.policy.panovggt import PanoVGGTConfig
from panovln_cli.policy.range_estimator import (
    DEPTH_MIN_M,
    RangeEstimator,
    build_depth_model,
    load_depth_model,
    predict_log_depth,
    save_depth_model,
)

DEPTH_SET = ["policy.geometry.encoder=depth", "policy.geometry.input_size=[256,128]",
             "policy.geometry.fusion_hidden=32", "policy.geometry.positional=true"]


@pytest.fixture(scope="module")
def range_file(tmp_path_factory):
    torch.manual_seed(0)
    model = build_depth_model(PanoVGGTConfig.tiny(), init_log_depth=1.0)
    path = tmp_path_factory.mktemp("range") / "panovggt-tiny-depth.safetensors"
    save_depth_model(model, path, PanoVGGTConfig.tiny())
    return path


def _cfg(*extra):
    return load_config("base/cpu", [*DEPTH_SET, *extra]).config


def _rgb(seed=0, h=120):
    return np.random.default_rng(seed).integers(0, 255, (h, 2 * h, 3), dtype=np.uint8)


def test_estimator_predicts_clamped_range_at_its_input_size(range_file):
    est = RangeEstimator.load(str(range_file))
    assert est.input_size == (252, 126) and not any(p.requires_grad for p in est.model.parameters())
    rgb = np.stack([_rgb(0), _rgb(1)])  # 240x120: resized to 252x126 as the pretraining data was
    rng = est.predict(rgb)
    assert rng.shape == (2, 126, 252) and rng.dtype == np.float32
    assert rng.min() >= DEPTH_MIN_M and rng.max() <= DEPTH_MAX_M
    # the same numbers as the training code's own prediction of the resized image
    import cv2

    x = cv2.resize(rgb[0], (252, 126), interpolation=cv2.INTER_AREA)
    ref = predict_log_depth(load_depth_model(range_file), torch.from_numpy(x).permute(2, 0, 1)[None].float() / 255)
    assert np.allclose(rng[0], ref[0].detach().exp().clamp(DEPTH_MIN_M, DEPTH_MAX_M).numpy(), rtol=1e-5)
    with pytest.raises(DataError, match="uint8 RGB"):
        est.predict(np.zeros((126, 252), np.float32))


def test_missing_or_wrong_file_and_wrong_encoder_are_clear_errors(tmp_path, range_file):
    with pytest.raises(DataError, match="range network not found") as e:
        RangeEstimator.load(str(tmp_path / "nope.safetensors"))
    assert e.value.where == "policy.geometry.range_from_rgb" and "geometry-pretrain" in e.value.fix
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"not a safetensors file")
    with pytest.raises(DataError, match="not a range network"):
        RangeEstimator.load(str(bad))
    from safetensors import safe_open
    from safetensors.torch import save_file

    with safe_open(str(range_file), "pt") as f:
        meta = f.metadata()  # our config, someone else's tensors
    other = tmp_path / "other.safetensors"
    save_file({"weight": torch.zeros(2, 2)}, str(other), metadata=meta)
    with pytest.raises(DataError, match="not a range network"):
        RangeEstimator.load(str(other))
    cfg = load_config("base/cpu", ["policy.geometry.encoder=panovggt", "policy.geometry.tiny=true",
                                   f"policy.geometry.range_from_rgb={range_file}"]).config
    with pytest.raises(ConfigError, match="feeds the depth encoder"):
        build_geometry_encoder(cfg.policy.geometry)
    none = load_config("base/cpu", ["policy.geometry.encoder=none", f"policy.geometry.range_from_rgb={range_file}"])
    with pytest.raises(ConfigError, match="encoder is 'none'"):  # never silently ignored
        build_geometry_encoder(none.config.policy.geometry)
    with pytest.raises(ConfigError, match="encoder is 'none'"):
        make_policy("panovln", none.config)


def test_depth_encoder_on_rgb_equals_the_encoder_on_the_predicted_range(range_file):
    cfg = _cfg(f"policy.geometry.range_from_rgb={range_file}")
    enc = build_geometry_encoder(cfg.policy.geometry)
    plain = DepthPatchEncoder((256, 128), positional=True)
    assert isinstance(enc, DepthPatchEncoder) and not enc.needs_depth and plain.needs_depth
    assert enc.state_dict().keys() == plain.state_dict().keys()  # the estimator is not in the policy's weights
    rgb = _rgb(3)
    g = enc.encode(rgb)
    ref = plain.encode(enc.estimator.predict(rgb))
    assert g.shape == ref.shape == (1, plain.feature_dim, 8, 16) and torch.allclose(g, ref)


def test_a_depth_policy_plans_from_rgb_alone_and_the_setting_is_a_run_time_override(range_file, tmp_path):
    with torch_threads(1):
        pol = make_policy("panovln", _cfg())
        pol.save_pretrained(str(tmp_path / "ck"))  # a policy trained on the simulator's depth
        assert pol.needs_depth
        runtime = _cfg(f"policy.geometry.range_from_rgb={range_file}").policy
        assert checkpoint_policy_config(str(tmp_path / "ck"), runtime).geometry.range_from_rgb == str(range_file)
        assert checkpoint_policy_config(str(tmp_path / "ck"), _cfg().policy).geometry.range_from_rgb is None
        rgb = PanoVLNPolicy.from_pretrained(str(tmp_path / "ck"), runtime=runtime)
        assert not rgb.needs_depth and rgb.network.geometry.estimator is not None
        frames = [_rgb(s) for s in range(3)]
        plan = rgb.plan(PolicyInput("go to the kitchen", 2, frames[-1], ListHistory(frames), episode_id="e"))
        assert len(plan.actions) == 18
        # the same plan as the simulator-depth policy given the estimator's range as its depth
        est = rgb.network.geometry.estimator.predict(frames[-1])[0]
        ref = pol.plan(PolicyInput("go to the kitchen", 2, frames[-1], ListHistory(frames), episode_id="e",
                                   depth=est))
    assert plan.actions == ref.actions and np.allclose(plan.q, ref.q, atol=1e-5)


def test_training_reads_the_rgb_frame_not_a_depth_frame(range_file):
    from panovln_cli.training.samples import TrainSample, depth_key

    s = TrainSample(episode_id="e", scene_id="s", instruction="go", step=3, target=(1,) * 18, history=(0,))
    assert depth_key(s, _cfg()) is not None
    assert depth_key(s, _cfg(f"policy.geometry.range_from_rgb={range_file}")) is None


def test_the_robot_server_accepts_a_depth_policy_with_a_range_network(range_file):
    from panovln_cli.robot.launch import build_server_policy

    cfg = _cfg(f"policy.geometry.range_from_rgb={range_file}")
    with torch_threads(1):
        policy, _ = build_server_policy(cfg)
    assert not policy.needs_depth
    with pytest.raises(ConfigError, match="range_from_rgb"):
        build_server_policy(_cfg())


def test_teacher_forcing_trains_the_fusion_on_predicted_range_and_leaves_the_estimator_frozen(range_file):
    from panovln_cli.policy.inputs import build_training_example, collate_training

    cfg = _cfg(f"policy.geometry.range_from_rgb={range_file}")
    with torch_threads(1):
        pol = make_policy("panovln", cfg)
        net = pol.network
        frames = [_rgb(s, h=64) for s in range(3)]  # the training frame cache's current size (128x64 here)
        examples = [build_training_example(net.backbone, cfg.policy, "go to the kitchen", frames[-1], frames[:2],
                                           ["forward"] * 18, vocab=pol.vocab, geometry_cfg=cfg.policy.geometry)
                    for _ in range(2)]  # no depth given
        batch = collate_training(examples, pad_token_id=0)
        assert batch["geometry_input"].shape == (2, 64, 128, 3) and batch["geometry_input"].dtype == np.uint8
        net.train()
        out = net(batch)
        out.loss.backward()
    assert torch.isfinite(out.loss)
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in net.fusion.parameters())
    assert all(p.grad is None for p in net.geometry.estimator.model.parameters())

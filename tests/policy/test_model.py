"""PanoVLNPolicy: the Policy protocol, checkpoints, geometry fusion on the current image, training."""

from __future__ import annotations

import os

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.actions import ACTIONS
from panovln_cli.config import load_config
from panovln_cli.errors import DataError
from panovln_cli.policy.base import ListHistory, Plan, Policy, PolicyInput, make_policy
from panovln_cli.policy.model import FUSION_FILE, GEOMETRY_FILE, POLICY_FILE, PanoVLNPolicy

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _cfg(*overrides):
    return load_config("base/cpu", list(overrides)).config


@pytest.fixture(scope="module")
def policy():
    return make_policy("panovln", _cfg())


def _frames(n, seed=0, h=120):
    rng = np.random.default_rng(seed)
    return [rng.integers(0, 255, (h, 2 * h, 3), dtype=np.uint8) for _ in range(n)]


def _inp(frames, step, instr="walk to the kitchen and stop", ep="e"):
    return PolicyInput(instr, step, frames[step], ListHistory(frames[: step + 1]), episode_id=ep)


def test_plan_follows_the_policy_protocol(policy):
    assert isinstance(policy, Policy) and policy.name == "panovln" and policy.horizon == 18
    frames = _frames(31)
    policy.reset("e")
    plan = policy.plan(_inp(frames, 30))
    assert isinstance(plan, Plan) and len(plan.actions) == 18 and all(a in ACTIONS for a in plan.actions)
    assert np.allclose(plan.q.sum(1), 1.0) and plan.uncertainty.shape == (18,)
    info = plan.info
    assert info["current_tokens"] == 24 and info["history_tokens"] == [8] * 10  # 256x96, 128x64 at CPU scale
    assert info["visual_tokens"] == 24 + 10 * 8 and len(info["history_frames"]) == 10
    assert plan.latency_s > 0 and {"prefill_s", "decode_s", "vision_s"} <= set(info["timing"])
    first = policy.plan(_inp(frames, 0))  # no history yet: the prompt omits it
    assert first.info["history_tokens"] == [] and first.info["visual_tokens"] == 24


def test_save_and_load_checkpoint_gives_identical_plans(policy, tmp_path):
    ckpt = tmp_path / "ckpt"
    policy.save_pretrained(str(ckpt))
    policy.save_pretrained(str(ckpt))  # overwriting an existing checkpoint directory
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ckpt"]  # no temp dirs left behind
    for f in ("config.json", POLICY_FILE, FUSION_FILE, GEOMETRY_FILE, "tokenizer.json", "processor_config.json"):
        assert (ckpt / f).is_file(), f
    loaded = make_policy("panovln", _cfg("policy.history_cache=false"), checkpoint=str(ckpt))
    assert not loaded.cache.enabled  # run-time setting from the caller's config
    frames = _frames(12, seed=3)
    policy.reset("e")
    loaded.reset("e")
    a, b = policy.plan(_inp(frames, 11)), loaded.plan(_inp(frames, 11))
    assert a.actions == b.actions and np.array_equal(a.q, b.q)
    with pytest.raises(DataError):
        PanoVLNPolicy.from_pretrained(str(tmp_path))
    os.remove(ckpt / FUSION_FILE)
    with pytest.raises(DataError):
        PanoVLNPolicy.from_pretrained(str(ckpt))


def test_fusion_changes_only_the_current_image_and_keeps_counts(policy):
    from panovln_cli.policy.inputs import build_call_inputs

    net = policy.network
    assert net.uses_geometry
    frames = _frames(3, seed=5)
    call = build_call_inputs(net.backbone, policy.cfg, "go", frames[2], frames[:2], [0, 1],
                             geometry_cfg=policy.cfg.geometry)
    with torch.no_grad():
        feats = net.encode_each(call.images)
        grids = net.geometry_grids(call.geometry_input[None])
        fused = net.fuse_current(feats, [len(feats) - 1], grids,
                                 [(call.current_rows, call.current_cols, call.lat_top, call.lat_bottom)])
    assert [f.num_tokens for f in fused] == [f.num_tokens for f in feats]
    for a, b in zip(feats[:-1], fused[:-1]):
        assert torch.equal(a.merged, b.merged)  # history untouched
    delta = fused[-1].merged - feats[-1].merged
    assert delta.abs().sum(-1).gt(0).all()  # every current token got its geometry residual
    expect = net.fusion.alpha * net.fusion.project(
        __import__("panovln_cli.policy.fusion", fromlist=["align_to_tokens"]).align_to_tokens(
            grids[0], call.current_rows, call.current_cols, call.lat_top, call.lat_bottom))
    assert torch.allclose(delta, expect, atol=1e-5)


def test_teacher_forcing_forward_trains_fusion_not_geometry(policy):
    from panovln_cli.policy.inputs import build_training_example, collate_training

    net, cfg = policy.network, policy.cfg
    frames = _frames(4, seed=7)
    target = ["forward", "forward", "left"] + ["stop"] * 15
    exs = [build_training_example(net.backbone, cfg, "go left", frames[i + 1], frames[: i + 1], target,
                                  geometry_cfg=cfg.geometry) for i in range(2)]
    batch = collate_training(exs, net.backbone.tokenizer.pad_token_id)
    net.train()
    try:
        out = net(batch)
        assert torch.isfinite(out.loss)
        out.loss.backward()
        assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in net.fusion.parameters())
        assert all(p.grad is None for p in net.geometry.parameters())
        assert not net.geometry.training
    finally:
        net.zero_grad(set_to_none=True)
        net.eval()


@pytest.mark.parametrize("backbone", ["qwen3_vl", "qwen2_5_vl"])
def test_other_backbones_plan(backbone):
    pol = make_policy("panovln", _cfg(f"policy.backbone={backbone}"))
    plan = pol.plan(_inp(_frames(6, seed=9), 5))
    assert len(plan.actions) == 18 and np.allclose(plan.q.sum(1), 1.0)
    assert plan.info["visual_tokens"] == plan.info["current_tokens"] + sum(plan.info["history_tokens"])


def test_perspective_mode_uses_a_90_degree_view():
    pol = make_policy("panovln", _cfg("policy.observation=perspective", "policy.history_max_frames=2"))
    assert pol.network.uses_geometry  # the module exists; fusion is skipped for perspective views
    plan = pol.plan(_inp(_frames(4, seed=11), 3))
    assert plan.info["current_tokens"] == 15 * 20  # 640x480 pinhole view
    assert plan.info["history_tokens"] == [8 * 10] * 2  # 320x240 -> 320x256


def test_wrong_checkpoint_dirs_say_what_to_pass(tmp_path):
    with pytest.raises(DataError) as missing:
        PanoVLNPolicy.from_pretrained(str(tmp_path / "nope"))
    assert "not found" in missing.value.what and "panovln train" in missing.value.fix
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(DataError) as not_ckpt:
        PanoVLNPolicy.from_pretrained(str(empty))
    assert POLICY_FILE in not_ckpt.value.what
    # a training run's OUT: point at the checkpoints inside it
    step = tmp_path / "train-out" / "checkpoints" / "step-000025"
    step.mkdir(parents=True)
    (step / POLICY_FILE).write_text("{}")
    with pytest.raises(DataError) as outer:
        PanoVLNPolicy.from_pretrained(str(tmp_path / "train-out"))
    assert str(step) in outer.value.fix


def test_plan_batch_equals_plan_of_each_input_alone(policy):
    frames = _frames(30, seed=4)
    steps = [0, 5, 12, 29]  # 0..4 history frames: prompts of different lengths
    inps = [_inp(frames, s, instr="go" + " then left" * k, ep=f"b{k}") for k, s in enumerate(steps)]
    policy.reset()
    alone = [policy.plan(i) for i in inps]
    policy.reset()
    batch = policy.plan_batch(inps)
    assert policy.plan_batch([]) == []
    for a, b in zip(alone, batch):
        assert a.actions == b.actions and b.info["batch"] == len(inps)
        np.testing.assert_allclose(b.q, a.q, atol=1e-5)
        assert b.info["visual_tokens"] == a.info["visual_tokens"]
    with pytest.raises(ValueError, match="one input per episode"):
        policy.plan_batch([inps[1], inps[1]])


def test_plan_batch_with_cache_hits_and_misses_equals_each_episode_alone_uncached(policy):
    """One batch that mixes an episode whose history is cached, one with part of it cached, a fresh one
    (all misses) and one without history: every plan equals that episode's call alone with the cache
    off, and the cache holds each episode's own frames (one vision-tower call for the whole batch)."""
    eps = {f"m{k}": _frames(40, seed=10 + k) for k in range(4)}
    rounds = [{"m0": 20, "m1": 6}, {"m0": 21, "m1": 15, "m2": 33, "m3": 0}]
    policy.cache.enabled = True
    policy.reset()
    calls = []
    orig = policy.network.encode_each

    def counting(images):
        calls.append(len(images))
        return orig(images)

    policy.network.encode_each = counting
    try:
        batched = [policy.plan_batch([_inp(eps[e], s, ep=e) for e, s in r.items()]) for r in rounds]
    finally:
        policy.network.encode_each = orig
    assert len(calls) == len(rounds)  # one encode per batched call
    hits_after_second = policy.cache.stats.hits
    assert hits_after_second > 0
    for e in ("m0", "m1", "m2"):
        assert len(policy.cache.buckets[e].entries) > 0
    policy.cache.enabled = False
    try:
        for r, plans in zip(rounds, batched):
            for (e, s), b in zip(r.items(), plans):
                policy.reset(e)
                a = policy.plan(_inp(eps[e], s, ep=e))
                assert a.actions == b.actions, (e, s)
                np.testing.assert_allclose(b.q, a.q, atol=1e-5)
                assert a.info["history_frames"] == b.info["history_frames"]
    finally:
        policy.cache.enabled = True
        policy.reset()


def test_depth_geometry_policy_batches_fusing_each_current_image():
    pol = make_policy("panovln", _cfg("policy.geometry.encoder=depth", "policy.geometry.input_size=[256,128]"))
    assert pol.needs_depth
    frames = _frames(12, seed=5)
    rng = np.random.default_rng(2)
    inps = []
    for k, s in enumerate([0, 3, 11]):
        inp = _inp(frames, s, ep=f"d{k}")
        inp.depth = rng.uniform(0.5, 6.0, (120, 240)).astype(np.float32)
        inps.append(inp)
    pol.reset()
    alone = [pol.plan(i) for i in inps]
    pol.reset()
    batch = pol.plan_batch(inps)
    for a, b in zip(alone, batch):
        assert a.actions == b.actions
        np.testing.assert_allclose(b.q, a.q, atol=1e-5)


def test_encode_each_in_one_or_several_tower_calls_equals_encoding_each_image_alone(policy):
    """``encode_each`` concatenates the images' patches into as few vision-tower calls as
    ``max_patches_per_call`` allows; each image's features are the ones it gets alone (bit for bit on
    CPU) and are not views of the shared output."""
    from panovln_cli.policy.inputs import build_call_inputs

    net = policy.network
    frames = _frames(4, seed=9)
    call = build_call_inputs(net.backbone, policy.cfg, "go", frames[0], frames[1:], [0, 1, 2])
    images = call.images * 2
    with torch.inference_mode():
        alone = [net.encode_each([img])[0] for img in images]
        together = net.encode_each(images)
        old = net.max_patches_per_call
        net.max_patches_per_call = 100  # 96-patch current image + 32-patch history frames: several calls
        try:
            chunked = net.encode_each(images)
        finally:
            net.max_patches_per_call = old
    for a, b, c in zip(alone, together, chunked):
        assert a.grid_thw == b.grid_thw == c.grid_thw
        assert torch.equal(a.merged, b.merged) and torch.equal(a.merged, c.merged)
    assert together[0].merged.untyped_storage().nbytes() == together[0].merged.numel() * 4


def test_a_checkpoints_stop_gate_applies_unless_the_run_sets_one(policy, tmp_path):
    """``policy.stop_min_confidence`` is saved with the checkpoint; a run's value overrides it, 0 turns it off."""
    from panovln_cli.policy.model import PanoVLNPolicy

    ckpt = tmp_path / "gated"
    gated = PanoVLNPolicy(policy.network, policy.cfg.model_copy(update={"stop_min_confidence": 0.6}))
    gated.save_pretrained(str(ckpt))
    assert make_policy("panovln", _cfg(), checkpoint=str(ckpt)).cfg.stop_min_confidence == 0.6
    assert make_policy("panovln", _cfg("policy.stop_min_confidence=0.8"), checkpoint=str(ckpt)).cfg.stop_min_confidence == 0.8
    assert make_policy("panovln", _cfg("policy.stop_min_confidence=0"), checkpoint=str(ckpt)).cfg.stop_min_confidence == 0
    with pytest.raises(Exception, match="stop_min_confidence"):
        _cfg("policy.stop_min_confidence=1.5")

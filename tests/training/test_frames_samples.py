"""Frame cache (render once, atomic, resumable, content-addressed) and sample construction."""

import math

import numpy as np
import pytest

from panovln_cli.actions import FORWARD, LEFT, RIGHT, STOP
from panovln_cli.bench.format import Episode, Goal
from panovln_cli.config import load_config
from panovln_cli.erp import heading_to_quat
from panovln_cli.sim.base import Observation
from panovln_cli.training.dataset import TrainDataset
from panovln_cli.training.frames import FrameCache, FrameKey, state_headings, trajectory_poses
from panovln_cli.training.samples import (
    all_frame_keys,
    build_samples,
    frame_keys,
    history_indices,
    samples_for_episode,
)


class FakeSim:
    """Renders an ERP whose pixels encode the pose (x, z, heading) — enough to check what was rendered."""

    def __init__(self):
        self.scene_id = None
        self.renders = 0
        self.closed = False

    def load_scene(self, scene_id):
        self.scene_id = scene_id

    def render_erp(self, height=None, *, depth=False, state=None):
        self.renders += 1
        h = height or 16
        img = np.zeros((h, 2 * h, 3), np.uint8)
        img[..., 0] = int(round(state.position[0] * 10)) % 256
        img[..., 1] = int(round(state.position[2] * 10)) % 256
        img[..., 2] = int(round(math.degrees(state.heading))) % 256
        return Observation(img)

    def close(self):
        self.closed = True


def _episode(eid="7", actions=(FORWARD, FORWARD, LEFT, LEFT, FORWARD, RIGHT, STOP)):
    locs = [np.array([0.0, 0.0, 0.0])]
    for a in actions:
        p = locs[-1].copy()
        if a == FORWARD:
            p[0] += 0.25
        locs.append(p)
    return Episode(episode_id=eid, scene_id="synthetic/house_000.glb", start_position=np.zeros(3),
                   start_rotation=heading_to_quat(0.0), goals=[Goal(np.array([1.0, 0, 0]))],
                   instruction_text="go", gt_actions=list(actions), gt_locations=locs)


def _cfg(**over):
    ov = ["sim.erp_height=16", "policy.current_erp_size=[32,16]", "policy.history_erp_size=[16,8]",
          "policy.history_max_frames=2", "policy.horizon=4", "data.stride=3", "data.termination_window=1"]
    return load_config("smoke/train-tiny", ov + [f"{k}={v}" for k, v in over.items()]).config


def test_headings_follow_turns():
    h = state_headings(0.0, [LEFT, LEFT, RIGHT, FORWARD])
    assert h == pytest.approx([0, math.radians(15), math.radians(30), math.radians(15), math.radians(15)])
    poses = trajectory_poses(_episode())
    assert len(poses) == 8 and poses[3][1] == pytest.approx(math.radians(15))
    assert poses[2][0][0] == pytest.approx(0.5)


def test_samples_targets_history_and_keys():
    cfg = _cfg()
    ep = _episode()
    s = samples_for_episode(ep, cfg)
    steps = [x.step for x in s]
    assert steps == [0, 2, 3, 5, 6]  # grid 0,3,6 + turn onset 2 + termination 5,6
    by = {x.step: x for x in s}
    assert by[2].target_words == ["left", "left", "forward", "right"]
    assert by[6].target_words == ["stop"] * 4
    assert list(by[5].history) == history_indices(5, 2, cfg.policy.history_window, cfg.policy.history_sampling)
    cur, hist = frame_keys(by[5], cfg)
    assert cur.size == (32, 16) and all(k.size == (16, 8) for k in hist) and cur.trajectory
    # a changed trajectory under the same id gets other cache paths
    other = samples_for_episode(_episode(actions=(FORWARD, STOP)), cfg)[0]
    assert frame_keys(other, cfg)[0].relpath() != frame_keys(s[0], cfg)[0].relpath()


def test_cache_renders_once_resumes_and_feeds_the_dataset(tmp_path):
    cfg = _cfg()
    ep = _episode()
    samples = build_samples([ep], cfg)
    keys = all_frame_keys(samples, cfg)
    cache = FrameCache(tmp_path, cfg.sim)
    sim = FakeSim()
    eps = {(ep.scene_id, ep.episode_id): ep}
    n = cache.ensure(keys, eps, sim=sim)
    poses = {k.step for k in keys}
    assert n == len(keys) > len(poses) == sim.renders  # one render per pose, every size resized from it
    assert cache.ensure(keys, eps, sim=sim) == 0 and sim.renders == len(poses)  # everything cached
    victim = cache.path(keys[0])
    victim.unlink()
    assert cache.ensure(keys, eps, sim=sim) == 1  # resumable: only the missing frame
    assert not list(tmp_path.rglob("*.tmp"))
    ds = TrainDataset(samples, cache, cfg)
    item = ds[[x.step for x in samples].index(3)]
    assert item["current"].shape == (16, 32, 3)
    assert item["current"][0, 0, 2] == 15  # heading 15° after F, F, L
    assert item["current"][0, 0, 0] == 5  # x = 0.5 m
    assert len(item["history"]) == 2 and item["history"][0].shape == (8, 16, 3)
    assert item["target"] == ["left", "forward", "right", "stop"]


def test_sharded_ensure_splits_episodes(tmp_path):
    cfg = _cfg()
    eps = [_episode(str(i)) for i in range(4)]
    samples = build_samples(eps, cfg)
    keys = all_frame_keys(samples, cfg)
    cache = FrameCache(tmp_path, cfg.sim)
    by = {(e.scene_id, e.episode_id): e for e in eps}
    a = cache.ensure(keys, by, sim=FakeSim(), rank=0, world_size=2)
    b = cache.ensure(keys, by, sim=FakeSim(), rank=1, world_size=2)
    assert a > 0 and b > 0 and a + b == len(set(keys))


def test_training_history_rule_is_the_policy_rule():
    from panovln_cli.policy.inputs import history_indices as policy_rule

    for step in (0, 5, 15, 57, 150):
        for mode in ("grid", "linspace"):
            assert history_indices(step, 10, 100, mode) == policy_rule(step, 10, 100, mode)
    assert len(history_indices(15, 10, 100)) == 10


def test_frame_key_relpath():
    assert FrameKey("a/b.glb", "1", 3, (8, 4)).relpath().as_posix() == "a__b.glb/1/erp-8x4/00003.png"


class DepthSim(FakeSim):
    def render_erp(self, height=None, *, depth=False, state=None):
        obs = super().render_erp(height, depth=depth, state=state)
        if depth:
            h = height or 16
            d = np.full((h, 2 * h), 1.0 + state.position[0], np.float32)
            d[0, 0] = np.inf
            return Observation(obs.rgb, d)
        return obs


def test_depth_encoder_caches_16bit_range_frames_for_the_current_state(tmp_path):
    from panovln_cli.training.samples import depth_key

    cfg = _cfg(**{"policy.geometry.encoder": "depth", "policy.geometry.input_size": "[32,16]"})
    ep = _episode()
    samples = build_samples([ep], cfg)
    keys = all_frame_keys(samples, cfg)
    dkeys = [k for k in keys if k.mode == "depth"]
    assert len(dkeys) == len(samples) and all(k.size == (32, 16) for k in dkeys)
    assert depth_key(samples[0], _cfg()) is None  # no depth frames without the depth encoder
    cache = FrameCache(tmp_path, cfg.sim)
    sim = DepthSim()
    cache.ensure(keys, {(ep.scene_id, ep.episode_id): ep}, sim=sim)
    assert sim.renders == len({k.step for k in keys})  # RGB and range of a pose from one ray cast
    poses = trajectory_poses(ep)
    for k in keys:  # the same pixels as one render per frame
        ref = cache.render(DepthSim(), *poses[k.step], k.size, k.mode)
        got = cache.load(k)
        assert np.allclose(got, ref, atol=1e-3) if k.mode == "depth" else np.array_equal(got, ref)
    item = TrainDataset(samples, cache, cfg)[[x.step for x in samples].index(3)]
    d = item["depth"]
    assert d.dtype == np.float32 and d.shape == (16, 32)
    assert d[5, 5] == pytest.approx(1.5, abs=1e-3)  # x = 0.5 m at state 3, stored in millimetres
    assert d.max() == pytest.approx(20.0, abs=1e-3)  # the inf ray is clamped to DEPTH_MAX_M


def test_training_frames_follow_the_policy_render_size(tmp_path):
    """Issue 16 item 16: training renders as evaluation does -- with the geometry encoder on, the
    current frame is stored at the encoder's size (1036x518) from a render at that height, so the
    encoder never sees an upsampled 960x480 frame; history frames come from the same render height."""
    from panovln_cli.training.samples import erp_render_height, frame_sizes

    paper = load_config("base/default").config
    assert frame_sizes(paper) == ((1036, 518), (448, 224)) and erp_render_height(paper) == 518
    off = load_config("base/default", ["policy.geometry.encoder=none"]).config
    assert frame_sizes(off) == ((960, 480), (448, 224)) and erp_render_height(off) == 480
    cpu = load_config("base/cpu").config  # tiny presets: unchanged
    assert frame_sizes(cpu) == ((256, 128), (128, 64)) and erp_render_height(cpu) == 240

    heights = []

    class Sim(FakeSim):
        def render_erp(self, height=None, *, depth=False, state=None):
            heights.append(height)
            return super().render_erp(height, depth=depth, state=state)

    cache = FrameCache(tmp_path, paper.sim, erp_height=erp_render_height(paper))
    img = cache.render(Sim(), np.zeros(3), 0.0, (1036, 518), "erp")
    assert heights == [518] and img.shape == (518, 1036, 3)
    assert FrameCache(tmp_path, paper.sim).erp_height == paper.sim.erp_height

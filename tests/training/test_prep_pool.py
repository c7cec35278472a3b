"""Data preparation on several cores (training/prep_pool.py): the frame cache and the recovery
roll-outs rendered by a pool of processes are the ones a single process makes."""

from __future__ import annotations

import pytest

from panovln_cli.config import load_config
from panovln_cli.training import prep_pool
from pool_helpers import HOLD_TASK, assert_workers_die_with_parent

SMALL = ["bench.houses_train=1", "bench.houses_val_unseen=1", "bench.houses_val_dev=0", "bench.episodes_per_house=3",
         "bench.val_seen_per_house=0", "sim.erp_height=32", "policy.current_erp_size=[64,32]",
         "policy.history_erp_size=[32,16]", "policy.geometry.input_size=[64,32]", "data.stride=12"]


def test_default_workers_use_two_cores_alone_and_one_per_rank(monkeypatch):
    monkeypatch.setattr(prep_pool.os, "sched_getaffinity", lambda _pid: {0, 1, 2, 3}, raising=False)
    assert prep_pool.default_prep_workers(None, 1) == 2
    assert prep_pool.default_prep_workers(None, 8) == 1  # torchrun ranks share the node already
    assert prep_pool.default_prep_workers(3, 8) == 3
    monkeypatch.setattr(prep_pool.os, "sched_getaffinity", lambda _pid: {0}, raising=False)
    assert prep_pool.default_prep_workers(None, 1) == 1
    assert load_config("smoke/train-tiny").config.train.prep_workers is None


def test_chunks_keep_order_and_weights():
    assert prep_pool.chunked("abcde", [3, 1, 1, 5, 1], 3) == [["a"], ["b", "c", "d"], ["e"]]
    assert prep_pool.chunked([], [], 3) == []


def test_worker_sims_only_inside_a_worker():
    with pytest.raises(RuntimeError, match="prep_pool worker"):
        prep_pool.worker_sims()


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    from panovln_cli.training.samples import load_training_episodes

    d = tmp_path_factory.mktemp("prep")
    cfg = load_config("smoke/train-tiny-depth-pos", [*SMALL, f"bench.synthetic_dir={d / 'bench'}"]).config
    return d, cfg, load_training_episodes(cfg)


def test_pooled_frame_cache_and_recovery_equal_one_process(small):
    from panovln_cli.training.frames import FrameCache
    from panovln_cli.training.recovery import recovery_samples
    from panovln_cli.training.samples import all_frame_keys, build_samples, erp_render_height

    d, cfg, episodes = small
    assert len(episodes) >= 3 and cfg.train.recovery_rollouts == 1
    one = recovery_samples(cfg, episodes, workers=1)
    two = recovery_samples(cfg, episodes, workers=2)
    assert [e.episode_id for e in two[0]] == [e.episode_id for e in one[0]]
    assert [e.gt_actions for e in two[0]] == [e.gt_actions for e in one[0]]
    assert list(map(str, two[1])) == list(map(str, one[1])) and one[1]  # same samples, same order

    eps = list(episodes) + one[0]
    samples = build_samples(episodes, cfg) + one[1]
    keys = all_frame_keys(samples, cfg)
    assert {k.mode for k in keys} == {"erp", "depth"}
    by_key = {(e.scene_id, str(e.episode_id)): e for e in eps}
    files = {}
    for w in (1, 2):
        cache = FrameCache(d / f"frames-{w}", cfg.sim, erp_height=erp_render_height(cfg))
        seen: list[tuple[int, int]] = []

        def tick(done, total, _what, seen=seen):
            seen.append((done, total))

        assert cache.ensure(keys, by_key, workers=w, progress=tick) == len(set(keys))
        assert seen[-1][0] == seen[-1][1] == len(set(keys))
        files[w] = {p.relative_to(cache.root): p.read_bytes() for p in cache.root.rglob("*.png")}
        assert cache.ensure(keys, by_key, workers=w) == 0  # resumable: nothing left to render
    assert files[1] == files[2] and len(files[1]) == len(set(keys))
    # the one-cast render of a pose has the pixels of one render per frame (the cache before pooling)
    import numpy as np

    from panovln_cli.sim.base import SimulatorPerScenesDir
    from panovln_cli.training.frames import trajectory_poses

    cache = FrameCache(d / "frames-1", cfg.sim, erp_height=erp_render_height(cfg))
    ep = episodes[0]
    mine = [k for k in keys if k.episode_id == str(ep.episode_id)][:8]
    with SimulatorPerScenesDir(cfg.sim) as sims:
        sim = sims.get(str(ep.extra.get("_scenes_dir", cfg.sim.scenes_dir)))
        sim.load_scene(ep.scene_id)
        poses = trajectory_poses(ep, sim)
        for k in mine:
            ref = cache.render(sim, *poses[k.step], k.size, k.mode)
            got = cache.load(k)
            assert np.allclose(got, ref, atol=1e-3) if k.mode == "depth" else np.array_equal(got, ref)


def test_batched_dagger_rollouts_equal_one_episode_at_a_time(small):
    """DAgger's roll-outs run on the batched evaluation runner (eval.batch episodes in flight, the
    learner's calls batched), optionally in a pool of processes; the visited trajectories and labelled
    samples are those of batch 1 in one process."""
    import torch

    from panovln_cli.training.api import build_policy
    from panovln_cli.training.dagger import rollout_round
    from panovln_cli.training.distributed import DistInfo

    d, _cfg, episodes = small
    runs = {}
    for b, workers in ((1, 1), (3, 1), (2, 2)):
        c = load_config("smoke/train-tiny-depth-pos", [*SMALL, f"bench.synthetic_dir={d / 'bench'}", f"eval.batch={b}",
                                                      "eval.max_steps=40", "train.dagger_beta=[0.5]"]).config
        torch.manual_seed(0)
        policy, _ = build_policy(c)
        runs[b, workers] = rollout_round(c, episodes, policy, 1, DistInfo(), workers=workers, scratch=d / f"r{b}")
    e1, s1, st1 = runs[1, 1]
    assert [e.episode_id for e in e1] == [f"{e.episode_id}@dagger1" for e in episodes]
    assert s1 and 0 < st1["expert_calls"] < st1["calls"]  # both the expert and the learner acted
    for key in ((3, 1), (2, 2)):  # batched; batched in two processes
        e, s, st = runs[key]
        assert [x.episode_id for x in e] == [x.episode_id for x in e1] and [x.gt_actions for x in e] == [x.gt_actions for x in e1]
        assert list(map(str, s)) == list(map(str, s1)) and st == st1, key
    assert not (d / "r2" / "rollout-policy").exists()  # the weights the workers loaded are removed


def test_dagger_rollouts_of_another_policy(small):
    """``train.dagger_rollout_policy``: the roll-outs follow that checkpoint (with its stop verifier), not
    the policy being trained, in one process or two; each stop state is labelled; the checkpoints stay."""
    import torch

    from panovln_cli.policy.model import PanoVLNPolicy
    from panovln_cli.training.api import build_policy
    from panovln_cli.training.dagger import rollout_round
    from panovln_cli.training.distributed import DistInfo
    from policy_helpers import goal_room_verifier, stop_loving

    d, _cfg, episodes = small
    base = [*SMALL, f"bench.synthetic_dir={d / 'bench'}", "eval.max_steps=40", "train.dagger_beta=[0.0]"]
    c = load_config("smoke/train-tiny-depth-pos", base).config
    torch.manual_seed(0)
    stop_loving(build_policy(c)[0]).save_pretrained(str(d / "navigator"))
    never = load_config("smoke/train-tiny-depth-pos", [*base, "policy.goal_room_head=true"]).config.policy
    goal_room_verifier(PanoVLNPolicy.from_config(never), -30.0).save_pretrained(str(d / "never"))
    torch.manual_seed(1)
    trainee, _ = build_policy(c)
    ext = [*base, f"train.dagger_rollout_policy={d / 'navigator'}"]
    e, s, _ = rollout_round(load_config("smoke/train-tiny-depth-pos", ext).config, episodes, trainee, 1, DistInfo())
    assert [x.gt_actions for x in e] == [[0]] * len(episodes)  # the navigator's: it stops at once
    assert {(x.episode_id, x.step) for x in s} == {(x.episode_id, 0) for x in e}  # its stop state, labelled
    vetoed = {}
    for workers in (1, 2):
        c2 = load_config("smoke/train-tiny-depth-pos", [*ext, f"train.dagger_rollout_verifier={d / 'never'}"]).config
        vetoed[workers] = rollout_round(c2, episodes, trainee, 1, DistInfo(), workers=workers, scratch=d / f"v{workers}")
    e, s, st = vetoed[1]
    assert all(len(x.gt_actions) >= 40 and 0 not in x.gt_actions[:-1] for x in e)  # no stop: the verifier vetoes
    assert [x.gt_actions for x in vetoed[2][0]] == [x.gt_actions for x in e] and vetoed[2][2] == st
    assert list(map(str, vetoed[2][1])) == list(map(str, s))
    assert (d / "navigator").is_dir() and (d / "never").is_dir()


def test_dagger_rollout_settings_are_checked(tmp_path):
    from panovln_cli.errors import ConfigError, DataError
    from panovln_cli.training.api import check_dagger_rollout
    from panovln_cli.training.dagger import stop_states

    def cfg(*sets):
        return load_config("smoke/train-tiny", list(sets)).config

    with pytest.raises(ConfigError, match="no train.dagger_rollout_policy"):
        check_dagger_rollout(cfg(f"train.dagger_rollout_verifier={tmp_path}"))
    with pytest.raises(ConfigError, match="no DAgger rounds"):
        check_dagger_rollout(cfg(f"train.dagger_rollout_policy={tmp_path}"))
    with pytest.raises(DataError):
        check_dagger_rollout(cfg(f"train.dagger_rollout_policy={tmp_path}", "train.dagger_rounds=1"))
    check_dagger_rollout(cfg())  # plain DAgger / none: nothing to check
    rec = {"actions": [1, 1, 0], "positions": [[0, 0, 0]] * 4, "stop_called": True}
    assert stop_states(cfg(), rec) == []  # plain DAgger: the sampling rule alone
    ext = cfg(f"train.dagger_rollout_policy={tmp_path}", "train.dagger_rounds=1")
    assert stop_states(ext, rec) == [2] and stop_states(ext, {**rec, "stop_called": False}) == []


WORKER_SCRIPT = HOLD_TASK + '''
if __name__ == "__main__":
    from panovln_cli.config import load_config
    from panovln_cli.training import prep_pool
    out = sys.argv[1]
    prep_pool.run_chunks(hold, [(out,), (out,)], 2, load_config("base/cpu").config.sim, lambda i, r: None)
'''


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="reads /proc")
def test_workers_exit_when_the_training_is_killed(tmp_path):
    """A training killed with SIGKILL runs no clean-up; its pool workers notice and exit within seconds."""
    assert_workers_die_with_parent(WORKER_SCRIPT, tmp_path)

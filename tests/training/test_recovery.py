"""Recovery data (DART-style): expert roll-outs perturbed by random bursts, relabelled by the expert."""

import numpy as np

from panovln_cli.actions import FORWARD, LEFT, RIGHT, STOP
from panovln_cli.bench.format import Episode, Goal
from panovln_cli.config import load_config
from panovln_cli.erp import heading_to_quat
from panovln_cli.sim.base import AgentState, StepResult
from panovln_cli.training import dagger, recovery


class LineSim:
    """A 1-D corridor along -Z: forward moves 0.25 m, turns change the heading only (enough for roll-outs)."""

    scene_id = "s.glb"

    def __init__(self):
        self.pos, self.heading = np.zeros(3), 0.0
        self.steps = []

    def load_scene(self, scene_id):
        self.scene_id = scene_id

    def close(self):
        pass

    def reset(self, position, rotation):
        self.pos, self.heading = np.asarray(position, float).copy(), 0.0
        return self._state()

    def _state(self):
        return AgentState.from_heading(self.pos.copy(), self.heading)

    def step(self, a):
        self.steps.append(a)
        if a == FORWARD:
            self.pos = self.pos + np.array([0.0, 0.0, -0.25])
        elif a in (LEFT, RIGHT):
            self.heading += 0.26 if a == LEFT else -0.26
        return StepResult(self._state(), collided=False)


def _ep():
    return Episode(episode_id="9", scene_id="s.glb", start_position=np.zeros(3), start_rotation=heading_to_quat(0.0),
                   goals=[Goal(np.array([0.0, 0, -2.0]))], instruction_text="walk ahead",
                   gt_actions=[FORWARD] * 8 + [STOP])


def _expert(sim, state, goal, max_steps=500, **_):
    """Shortest path on the line: walk the remaining distance, then stop."""
    n = int(round((state.position[2] - goal[2]) / 0.25))
    return [FORWARD] * max(n, 0) + [STOP], None


def test_noisy_rollout_has_bursts_replans_and_ends_with_the_expert_stop(monkeypatch):
    from panovln_cli.sim import follower

    monkeypatch.setattr(follower, "shortest_path_actions", _expert)
    sim = LineSim()
    rec, after = recovery.noisy_expert_rollout(sim, _ep(), np.random.default_rng(3), noise=0.3, burst=4,
                                               max_steps=200)
    acts = rec["actions"]
    assert acts[-1] == STOP and len(rec["positions"]) == len(rec["rotations"]) == len(acts) + 1
    assert after and all(0 < t <= len(acts) for t in after)  # bursts happened and ended
    assert any(a in (LEFT, RIGHT) for a in acts)  # random turns the expert never makes on a line
    assert abs(rec["positions"][-1][2] - (-2.0)) < 1e-9 or acts.count(FORWARD) >= 8
    again, _ = recovery.noisy_expert_rollout(LineSim(), _ep(), np.random.default_rng(3), noise=0.3, burst=4,
                                             max_steps=200)
    assert again == rec  # seeded
    clean, none = recovery.noisy_expert_rollout(LineSim(), _ep(), np.random.default_rng(3), noise=0.0, burst=4,
                                                max_steps=200)
    assert none == [] and clean["actions"] == [FORWARD] * 8 + [STOP]


def test_recovery_samples_are_labelled_by_the_expert_at_burst_ends(monkeypatch):
    import panovln_cli.sim.base as sim_base
    from panovln_cli.sim import follower

    monkeypatch.setattr(follower, "shortest_path_actions", _expert)
    labelled = []

    def fake_label(sim, state, goal, h):
        labelled.append(tuple(np.round(state.position, 3)))
        return ([FORWARD] * h)[:h]

    monkeypatch.setattr(dagger, "expert_actions", fake_label)
    monkeypatch.setattr(sim_base, "make_simulator", lambda cfg, scenes_dir=None: LineSim())
    cfg = load_config("smoke/train-tiny-recovery", ["policy.horizon=4", "train.recovery_noise=0.3",
                                                    "train.recovery_burst=3"]).config
    assert cfg.train.recovery_rollouts == 1
    eps, samples = recovery.recovery_samples(cfg, [_ep(), _ep()])
    assert [e.episode_id for e in eps] == ["9@recovery1", "9@recovery1"]
    assert samples and all(s.source == "recovery" and s.target == (FORWARD,) * 4 for s in samples)
    assert len(labelled) == len(samples)
    # the states right after each burst are among the labelled ones
    _, after = recovery.noisy_expert_rollout(LineSim(), _ep(), np.random.default_rng(
        recovery.stable_seed(cfg.train.seed, ("recovery", "9", 1))), noise=0.3, burst=3, max_steps=cfg.eval.max_steps)
    assert set(after) <= {s.step for s in samples[: len(samples) // 2]}


def test_recovery_is_off_by_default_and_in_the_train_tiny_variants():
    assert load_config("smoke/train-tiny").config.train.recovery_rollouts == 0
    c = load_config("smoke/train-tiny-depth").config
    assert c.train.recovery_rollouts == 1 and c.policy.geometry.encoder == "depth"


def test_recovery_shards_are_written_once_and_read_back_by_every_rank(monkeypatch, tmp_path):
    import panovln_cli.sim.base as sim_base
    from panovln_cli.sim import follower

    monkeypatch.setattr(follower, "shortest_path_actions", _expert)
    monkeypatch.setattr(dagger, "expert_actions", lambda sim, state, goal, h: [FORWARD] * h)
    calls = []
    monkeypatch.setattr(sim_base, "make_simulator", lambda cfg, scenes_dir=None: calls.append(1) or LineSim())
    cfg = load_config("smoke/train-tiny-recovery", ["policy.horizon=4", "train.recovery_noise=0.3"]).config
    eps = [_ep(), Episode(**{**_ep().__dict__, "episode_id": "10"})]
    for r in range(2):
        recovery.write_recovery_shard(cfg, eps, tmp_path, r, 2)
    n = len(calls)
    recovery.write_recovery_shard(cfg, eps, tmp_path, 0, 2)  # current: not rolled out again
    assert len(calls) == n
    pe, samples = recovery.read_recovery(cfg, eps, tmp_path, 2)
    assert sorted(e.episode_id for e in pe) == ["10@recovery1", "9@recovery1"]
    one, one_samples = recovery.recovery_samples(cfg, eps)
    assert sorted(map(str, samples)) == sorted(map(str, one_samples))  # sharding changes nothing
    other = load_config("smoke/train-tiny-recovery", ["policy.horizon=4", "train.recovery_noise=0.2"]).config
    import pytest

    from panovln_cli.errors import DataError

    with pytest.raises(DataError, match="other settings"):
        recovery.read_recovery(other, eps, tmp_path, 2)

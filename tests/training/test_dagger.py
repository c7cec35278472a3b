"""DAgger pieces: beta schedule, per-call mixing, expert relabelling of visited states."""

import numpy as np

from panovln_cli.actions import FORWARD, LEFT, STOP
from panovln_cli.bench.format import Episode, Goal
from panovln_cli.config import load_config
from panovln_cli.erp import heading_to_quat
from panovln_cli.policy.base import PolicyInput, one_hot_plan
from panovln_cli.training import dagger


class Learner:
    name, horizon, needs_observation = "learner", 4, True

    def __init__(self):
        self.calls = 0

    def reset(self, episode=None, sim=None):
        pass

    def plan(self, inp):
        self.calls += 1
        return one_hot_plan([LEFT] * 4)


def _ep():
    return Episode(episode_id="3", scene_id="s.glb", start_position=np.zeros(3), start_rotation=heading_to_quat(0.0),
                   goals=[Goal(np.array([2.0, 0, 0]))], instruction_text="go", gt_actions=[FORWARD, STOP],
                   gt_locations=[np.zeros(3), np.array([0.25, 0, 0]), np.array([0.25, 0, 0])])


def test_beta_schedule():
    assert dagger.beta_for_round([0.9, 0.5], 1) == 0.9
    assert dagger.beta_for_round([0.9, 0.5], 2) == 0.5 and dagger.beta_for_round([0.9, 0.5], 5) == 0.5
    assert dagger.beta_for_round([], 1) == 0.0


def test_mixing_is_per_call_seeded_and_respects_beta(monkeypatch):
    monkeypatch.setattr(dagger, "expert_actions", lambda sim, state, goal, h: [FORWARD] * h)
    inp = PolicyInput("go", 0, np.zeros((2, 4, 3), np.uint8), None, "3")
    for beta, want in ((1.0, "forward"), (0.0, "left")):
        m = dagger.MixedPolicy(Learner(), beta, 4, seed=0, round_=1)
        m.reset(_ep(), sim=None)
        assert {m.plan(inp).actions[0] for _ in range(5)} == {want}
    runs = []
    for _ in range(2):
        m = dagger.MixedPolicy(Learner(), 0.5, 4, seed=1, round_=2)
        m.reset(_ep(), sim=None)
        runs.append([m.plan(inp).actions[0] for _ in range(40)])
    assert runs[0] == runs[1] and 5 < runs[0].count("forward") < 35
    m.reset(_ep(), sim=None)  # a new episode restarts the per-episode call index, not the totals
    m.plan(inp)
    assert (m.calls, m.total_calls) == (1, 41)
    assert m.expert_calls in (runs[1].count("forward"), runs[1].count("forward") + 1)


def test_label_rollout_uses_expert_from_visited_states(monkeypatch):
    seen = []

    def fake_expert(sim, state, goal, h):
        seen.append(tuple(np.round(state.position, 3)))
        return [FORWARD] * (h - 1) + [STOP]

    monkeypatch.setattr(dagger, "expert_actions", fake_expert)
    cfg = load_config("smoke/train-tiny", ["policy.horizon=4", "data.stride=2", "policy.history_max_frames=2"]).config
    rec = {"actions": [LEFT, LEFT, FORWARD, STOP],
           "positions": [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, -0.25], [0, 0, -0.25]],
           "rotations": [list(heading_to_quat(h)) for h in (0, 0.26, 0.52, 0.52, 0.52)]}
    ep, samples = dagger.label_rollout(None, _ep(), rec, cfg, 1)
    assert ep.episode_id == "3@dagger1" and ep.gt_actions == [LEFT, LEFT, FORWARD, STOP]
    assert abs(ep.extra[dagger.HEADINGS_KEY][1] - 0.26) < 1e-6
    assert all(s.source == "dagger" and s.target == (FORWARD, FORWARD, FORWARD, STOP) for s in samples)
    # 4 states (the last is the stop state): grid {0, 2} + turn onset {0} + termination {0..3}
    assert [s.step for s in samples] == [0, 1, 2, 3]
    assert len(seen) == len(samples) and (0.0, 0.0, -0.25) in seen


def test_batched_mixture_plans_each_episode_in_its_own_scene(monkeypatch):
    """With several episodes in flight the shared simulator may be in another episode's scene: the
    expert plans in the episode's scene, and the simulator is put back as it was."""
    from panovln_cli.sim.base import AgentState

    class Sim:
        def __init__(self):
            self.scene_id, self.state, self.loads = "a.glb", AgentState.from_heading(np.ones(3), 0.5), []

        def load_scene(self, s):
            self.scene_id = s
            self.loads.append(s)

        def get_state(self):
            return self.state

        def set_state(self, st):
            self.state = st

    seen = []
    monkeypatch.setattr(dagger, "expert_actions", lambda sim, state, goal, h: seen.append(sim.scene_id) or [FORWARD] * h)

    class BatchLearner(Learner):
        def plan_batch(self, inputs):
            self.batches = [i.episode_id for i in inputs]
            return [one_hot_plan([LEFT] * 4) for _ in inputs]

    sim, learner = Sim(), BatchLearner()
    m = dagger.MixedPolicy(learner, 1.0, 4, seed=0, round_=1)
    other = Episode(**{**_ep().__dict__, "episode_id": "4", "scene_id": "b.glb"})
    m.reset(_ep(), sim=sim)
    m.reset(other, sim=sim)
    before = sim.state
    plans = m.plan_batch([PolicyInput("go", 0, None, None, "3"), PolicyInput("go", 0, None, None, "4")])
    assert [p.actions[0] for p in plans] == ["forward", "forward"] and seen == ["s.glb", "b.glb"]
    assert sim.scene_id == "a.glb" and sim.state is before  # put back
    m = dagger.MixedPolicy(learner, 0.0, 4, seed=0, round_=1)
    m.reset(_ep(), sim=sim)
    m.reset(other, sim=sim)
    plans = m.plan_batch([PolicyInput("go", 0, None, None, "3"), PolicyInput("go", 0, None, None, "4")])
    assert learner.batches == ["3", "4"] and {p.actions[0] for p in plans} == {"left"}  # one learner batch


def _samples(counts: dict[int, int], tag: str):
    from panovln_cli.training.samples import TrainSample

    out = []
    for a, n in counts.items():
        out += [TrainSample(episode_id=f"{tag}{a}-{i}", scene_id="s.glb", instruction="go", step=i,
                            target=(a,) * 4, history=()) for i in range(n)]
    return out


def test_balanced_subset_keeps_the_reference_class_shares():
    from collections import Counter

    from panovln_cli.actions import RIGHT

    ref = _samples({STOP: 10, FORWARD: 40, LEFT: 25, RIGHT: 25}, "b")  # shares .1 / .4 / .25 / .25
    new = _samples({STOP: 3, FORWARD: 50, LEFT: 100, RIGHT: 60}, "d")  # mostly turns, few stops
    kept = dagger.balanced_subset(new, ref, seed=0)
    # the scarcest class (3 stops at share .1) allows K = 30: 3 stop, 12 forward, 7.5 -> 8 left and right
    assert Counter(s.target[0] for s in kept) == {STOP: 3, FORWARD: 12, LEFT: 8, RIGHT: 8}
    assert set(map(id, kept)) <= set(map(id, new))
    assert [new.index(s) for s in kept] == sorted(new.index(s) for s in kept)  # order of `new` kept
    assert [s.episode_id for s in dagger.balanced_subset(new, ref, seed=0)] == [s.episode_id for s in kept]
    assert [s.episode_id for s in dagger.balanced_subset(new, ref, seed=1)] != [s.episode_id for s in kept]


def test_balanced_subset_without_a_class_of_the_reference_adds_nothing():
    ref = _samples({STOP: 1, FORWARD: 1}, "b")
    assert dagger.balanced_subset(_samples({FORWARD: 9, LEFT: 5}, "d"), ref, seed=0) == []
    assert dagger.balanced_subset([], ref, seed=0) == []
    # a class the reference lacks is dropped; the others keep their shares
    kept = dagger.balanced_subset(_samples({STOP: 2, FORWARD: 5, LEFT: 5}, "d"), ref, seed=0)
    assert sorted(s.target[0] for s in kept) == [STOP, STOP, FORWARD, FORWARD]


def test_dagger_balance_is_off_by_default():
    assert load_config("smoke/train-tiny-depth-pos").config.train.dagger_balance is False

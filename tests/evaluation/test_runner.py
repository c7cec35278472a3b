"""The episode loop: CGE/fixed/random execution, stop handling, step limit, on-demand rendering."""

from __future__ import annotations

import numpy as np
import pytest
from eval_fakes import PlaneSim, make_episode

from panovln_cli.cge import CGE, FixedK, RandomK
from panovln_cli.config import load_config
from panovln_cli.evaluation.runner import EpisodeRunner, SimFrameHistory
from panovln_cli.metrics.nav import compare_metrics, metrics_of_record
from panovln_cli.policy.base import one_hot_plan
from panovln_cli.policy.reference import ForwardPolicy, OraclePolicy, RandomPolicy


def cfg(*over):
    return load_config(None, list(over)).config


class LookingPolicy:
    """Needs observations; samples two history frames; 2 forwards (uncertain) then stop."""

    name = "looking"
    horizon = 6
    needs_observation = True

    def __init__(self):
        self.seen = []

    def reset(self, episode=None, sim=None):
        self.calls = 0

    def plan(self, inp):
        self.seen.append((inp.observation.shape, len(inp.history)))
        for i in {0, max(len(inp.history) - 2, 0)}:
            inp.history.frame(i)
        self.calls += 1
        ids = [1, 1, 1, 1, 1, 1] if self.calls < 3 else [0] * 6
        return one_hot_plan(ids, 0.9)


def test_oracle_episode_succeeds_with_cge():
    c = cfg()
    sim = PlaneSim()
    r = EpisodeRunner(sim, OraclePolicy(c), CGE(), c)
    rec = r.run(make_episode(1, goal=(3.0, 0.0, -8.0)))
    assert rec["stop_called"] and rec["success"] and rec["spl"] > 0.9
    assert rec["actions"][-1] == 0
    assert len(rec["positions"]) == len(rec["actions"]) + 1 == len(rec["geodesic_to_goal"])
    assert all(p["executed"] == 18 or p is rec["plans"][-1] for p in rec["plans"])  # confidence 1 -> all H
    assert sim.renders == 0  # the oracle never looks: nothing rendered
    assert compare_metrics(rec, metrics_of_record(rec)) == []
    assert rec["episode_id"] == "1" and isinstance(rec["instruction"], str)


def test_fixed_k_and_random_k_execution_lengths():
    c = cfg()
    rec = EpisodeRunner(PlaneSim(), OraclePolicy(c), FixedK(6), c).run(make_episode(2, goal=(0, 0, -9.0)))
    assert [p["executed"] for p in rec["plans"][:-1]] == [6] * (len(rec["plans"]) - 1)
    rk = RandomK(1, 18, seed=3)
    a = EpisodeRunner(PlaneSim(), OraclePolicy(c), rk, c).run(make_episode(2, goal=(0, 0, -9.0)))
    b = EpisodeRunner(PlaneSim(), OraclePolicy(c), rk, c).run(make_episode(2, goal=(0, 0, -9.0)))
    assert [p["selected"] for p in a["plans"]] == [p["selected"] for p in b["plans"]]
    assert len({p["selected"] for p in a["plans"]}) > 1


def test_uncertain_plan_cge_executes_e_min_and_stop_truncates():
    c = cfg()
    pol = LookingPolicy()
    sim = PlaneSim()
    rec = EpisodeRunner(sim, pol, CGE(1.2, 4), c).run(make_episode(3))
    # u = -log 0.9 = 0.105 per action: U(6)=0.63 <= 1.2 -> all 6; third call stops at once
    assert [p["executed"] for p in rec["plans"]] == [6, 6, 1]
    assert rec["steps"] == 13 and rec["calls"] == 3 and rec["stop_called"]
    # on demand: the current frame + sampled history frames only, never every step
    assert sim.renders < len(rec["positions"])
    assert rec["renders"] == sim.renders


def test_render_every_step_when_not_on_demand():
    c = cfg("eval.render_on_demand=false")
    sim = PlaneSim()
    rec = EpisodeRunner(sim, LookingPolicy(), CGE(), c).run(make_episode(3))
    assert sim.renders == len(rec["positions"])  # after reset and after every step; history from the cache


def test_step_limit_without_stop():
    c = cfg("eval.max_steps=30")
    rec = EpisodeRunner(PlaneSim(), ForwardPolicy(c, max_forward=10_000), FixedK(18), c).run(make_episode(4))
    # the forward policy plans a stop at the last allowed action
    assert rec["steps"] == 30 and rec["stop_called"]
    c2 = cfg("eval.max_steps=25")

    class Never(ForwardPolicy):
        def plan(self, inp):
            return one_hot_plan([1] * self.horizon, 1.0)

    rec2 = EpisodeRunner(PlaneSim(), Never(c2), FixedK(18), c2).run(make_episode(4))
    assert rec2["steps"] == 25 and not rec2["stop_called"] and not rec2["success"]
    assert [p["executed"] for p in rec2["plans"]] == [18, 7]


def test_unreachable_goal_gives_inf_ne_not_nan():
    c = cfg()
    ep = make_episode(5, goal=(0.0, 9.0, -3.0))
    rec = EpisodeRunner(PlaneSim(), RandomPolicy(c), CGE(), c).run(ep)
    assert rec["ne"] == float("inf") and rec["success"] is False and rec["spl"] == 0.0


def test_perspective_observations():
    c = cfg("policy.observation=perspective", "sim.perspective_width=16", "sim.perspective_height=12")
    pol = LookingPolicy()
    EpisodeRunner(PlaneSim(), pol, CGE(), c).run(make_episode(6))
    assert pol.seen[0][0] == (12, 16, 3)


def test_frame_history_cache_and_bounds():
    rendered = []
    states = [1, 2, 3]
    h = SimFrameHistory(lambda s: rendered.append(s) or np.full((1, 1, 3), s, np.uint8), states, cache_size=2)
    assert len(h) == 3 and h.frame(-1)[0, 0, 0] == 3
    h.frame(2)
    assert rendered == [3]
    h.frame(0), h.frame(1), h.frame(2)
    assert rendered == [3, 1, 2, 3]
    states.append(4)
    assert len(h) == 4
    with pytest.raises(IndexError):
        h.frame(4)


def test_a_policy_that_needs_depth_gets_the_current_range_panorama():
    class DepthPolicy(LookingPolicy):
        needs_depth = True

        def plan(self, inp):
            self.seen.append(None if inp.depth is None else (inp.depth.shape, float(inp.depth[0, 0])))
            return one_hot_plan([0] * 6, 0.9) if len(self.seen) > 1 else one_hot_plan([1] * 6, 0.99)

    c = cfg("sim.erp_height=8")
    pol = DepthPolicy()
    rec = EpisodeRunner(PlaneSim(), pol, CGE(), c).run(make_episode(3))
    assert rec["calls"] == 2 and all(s is not None and s[0] == (8, 16) for s in pol.seen)
    # rendered at the state of each call (PlaneSim's fake range is 2 + x)
    assert pol.seen[0][1] == pytest.approx(2.0 + rec["positions"][0][0])
    assert pol.seen[1][1] == pytest.approx(2.0 + rec["positions"][6][0])
    other = LookingPolicy()
    EpisodeRunner(PlaneSim(), other, CGE(), c).run(make_episode(3))  # RGB policies: no depth


def test_a_depth_policy_gets_rgb_and_depth_of_a_new_pose_from_one_cast():
    """The current frame and its range panorama come from one render (twice as many before); a
    frame already memoised by pose gets its depth from a depth render of its own."""
    class DepthPolicy(LookingPolicy):
        needs_depth = True

        def plan(self, inp):
            self.seen.append(float(inp.depth[0, 0]))
            return one_hot_plan([2, 3] * 3, 0.99) if len(self.seen) < 3 else one_hot_plan([0] * 6, 0.9)

    c = cfg("sim.erp_height=8")
    sim, pol = PlaneSim(), DepthPolicy()
    rec = EpisodeRunner(sim, pol, CGE(), c).run(make_episode(3))
    # turns only: every call is at the start position, so calls 2 and 3 find its frame in the pose memo
    assert rec["calls"] == 3 and pol.seen == [pytest.approx(2.0 + rec["positions"][0][0])] * 3
    assert sim.renders == rec["renders"]  # no render of depth alone
    sim2, pol2 = PlaneSim(), DepthPolicy()
    runner = EpisodeRunner(sim2, pol2, CGE(), c)
    assert runner.depth_with_rgb
    es = runner.start(make_episode(3))
    inp = runner.policy_input(es)
    assert sim2.renders == 1 and inp.observation.shape[:2] == inp.depth.shape[:2] == (8, 16)
    runner.policy_input(es)  # the same pose again: the RGB frame is memoised, the depth is the one cast with it
    assert sim2.renders == 1


def test_panoramas_are_rendered_at_the_size_the_policy_declares():
    """Issue 16 item 16: a policy with a geometry encoder declares ``render_size`` (PanoVGGT 1036x518)
    and the runner renders there instead of at sim.erp_height (which the encoder would see upsampled);
    a smaller declared size never lowers sim.erp_height."""
    class EncoderPolicy(LookingPolicy):
        render_size = (36, 18)

    c = cfg("sim.erp_height=8")
    pol = EncoderPolicy()
    runner = EpisodeRunner(PlaneSim(), pol, CGE(), c)
    assert runner.erp_height == 18
    runner.run(make_episode(3))
    assert pol.seen and all(shape == (18, 36, 3) for shape, _ in pol.seen)
    small = EncoderPolicy()
    small.render_size = (8, 4)
    assert EpisodeRunner(PlaneSim(), small, CGE(), c).erp_height == 8
    plain = LookingPolicy()  # declares nothing: sim.erp_height
    EpisodeRunner(PlaneSim(), plain, CGE(), c).run(make_episode(3))
    assert all(shape == (8, 16, 3) for shape, _ in plain.seen)


def test_frame_history_renders_each_pose_once():
    from panovln_cli.sim.base import AgentState

    rendered = []

    def render(s):
        rendered.append(s)
        return np.full((2, 4, 3), len(rendered), np.uint8)

    a, b = AgentState.from_heading([0.0, 0, 0], 0.0), AgentState.from_heading([0.25, 0, 0], 0.0)
    a2 = AgentState(a.position.copy(), a.rotation.copy())  # the same pose again (stuck, turned back, stop)
    states = [a, b, a2, b]
    h = SimFrameHistory(render, states, cache_size=1)
    frames = [h.frame(i) for i in (0, 1, 2, 3, 0)]
    assert rendered == [a, b] and h.renders == 2
    assert frames[2] is frames[0] and frames[3] is frames[1] and frames[4] is frames[0]
    # a pose differing in the last bit of a coordinate is rendered
    states.append(AgentState.from_heading([np.nextafter(0.0, 1.0), 0, 0], 0.0))
    h.frame(4)
    assert h.renders == 3
    # the memo is bounded by bytes (oldest first), and 0 turns it off
    small = SimFrameHistory(render, states, cache_size=1, pose_cache_bytes=24)
    for i in (0, 1, 0):
        small.frame(i)
    assert small.renders == 3
    off = SimFrameHistory(render, states, cache_size=1, pose_cache_bytes=0)
    for i in (0, 2, 0):
        off.frame(i)
    assert off.renders == 3
    # states without a pose (fakes) fall back to the index cache
    ints = SimFrameHistory(lambda s: np.zeros((1, 1, 3), np.uint8), [1, 1], cache_size=1)
    ints.frame(0), ints.frame(1)
    assert ints.renders == 2

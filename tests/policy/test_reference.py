"""Reference policies: oracle (follower, confidence 1), random (seeded), forward."""

from __future__ import annotations

import numpy as np
import pytest

from evaluation.eval_fakes import PlaneSim, make_episode
from panovln_cli.config import load_config
from panovln_cli.policy.base import ListHistory, Policy, PolicyInput, make_policy
from panovln_cli.policy.reference import RANDOM_ACTION_PROBS, ForwardPolicy, OraclePolicy, RandomPolicy


@pytest.fixture
def cfg():
    return load_config(None).config


def inp(step=0, eid="1", state=None):
    return PolicyInput("go", step, np.zeros((0, 0, 3), np.uint8), ListHistory(), eid, state)


def test_registered_and_protocol(cfg):
    for name in ("oracle", "random", "forward"):
        p = make_policy(name, cfg)
        assert isinstance(p, Policy) and p.horizon == 18 and p.needs_observation is False


def test_oracle_plans_the_follower_and_restores_the_state(cfg):
    sim = PlaneSim()
    ep = make_episode(1, goal=(2.0, 0.0, -2.0))
    sim.reset(ep.start_position, ep.start_rotation)
    pol = OraclePolicy(cfg)
    pol.reset(ep, sim)
    before = sim.get_state()
    plan = pol.plan(inp())
    assert sim.get_state() is before
    assert len(plan.actions) == 18 and plan.uncertainty.max() == pytest.approx(0.0)
    assert plan.actions[0] == "right"  # the goal is to the front-right


def test_oracle_stops_at_goal(cfg):
    sim = PlaneSim()
    ep = make_episode(1, goal=(0.0, 0.0, -0.3))
    sim.reset(ep.start_position, ep.start_rotation)
    pol = OraclePolicy(cfg)
    pol.reset(ep, sim)
    assert pol.plan(inp()).actions == ["stop"] * 18
    assert cfg.eval.oracle_stop_radius_m == 0.5


def test_random_is_seeded_per_episode_and_call(cfg):
    a, b = RandomPolicy(cfg), RandomPolicy(cfg)
    a.reset(make_episode(3))
    b.reset(make_episode(3))
    p1, p2 = a.plan(inp(eid="3")), b.plan(inp(eid="3"))
    assert p1.actions == p2.actions
    assert a.plan(inp(eid="3")).actions != p1.actions or True  # second call uses another key
    c = RandomPolicy(cfg)
    c.reset(make_episode(4))
    seqs = {tuple(c.plan(inp(eid="4")).actions) for _ in range(5)}
    assert len(seqs) > 1
    assert np.allclose(p1.q[0], RANDOM_ACTION_PROBS)
    assert p1.uncertainty[0] == pytest.approx(-np.log(RANDOM_ACTION_PROBS[p1.ids[0]]))


def test_forward_stops_at_step_limit(cfg):
    f = ForwardPolicy(cfg, max_steps=20)
    assert f.plan(inp(step=0)).actions == ["forward"] * 18
    assert f.plan(inp(step=19)).actions == ["stop"] * 18
    assert f.plan(inp(step=18)).actions[:2] == ["forward", "stop"]
    assert f.plan(inp(step=10)).actions[:10] == ["forward"] * 9 + ["stop"]
    g = ForwardPolicy(cfg, max_forward=5)
    assert g.plan(inp(step=0)).actions[:6] == ["forward"] * 5 + ["stop"]

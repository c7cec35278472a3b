"""Stop-region labels (``train.stop_radius_m``): targets cut with a stop at the first state near the goal."""

from __future__ import annotations

import numpy as np
import pytest

from line_sim import LineSims
from panovln_cli.actions import FORWARD, LEFT, RIGHT, STOP
from panovln_cli.bench.format import Episode, Goal
from panovln_cli.config import load_config
from panovln_cli.erp import heading_to_quat
from panovln_cli.errors import ConfigError, DataError
from panovln_cli.training import stop_region as sr
from panovln_cli.training.samples import TrainSample

H = 4


def test_cut_target_stops_at_the_first_state_within_the_radius():
    fwd = [FORWARD] * 4
    # distances of the states after 0, 1, 2, 3 actions
    assert sr.cut_target(fwd, fwd, [3.0, 2.0, 1.4, 1.2], 1.5) == (FORWARD, FORWARD, STOP, STOP)
    assert sr.cut_target(fwd, fwd, [1.0, 0.8, 0.6, 0.4], 1.5) == (STOP,) * 4  # already inside: all stop
    assert sr.cut_target(fwd, fwd, [3.0, 2.8, 2.6, 2.4], 1.5) == tuple(fwd)  # never inside: unchanged
    # the target leaves the recorded trajectory after one action: later distances are not the target's
    assert sr.cut_target([FORWARD, LEFT, FORWARD, FORWARD], [FORWARD, RIGHT, FORWARD, FORWARD],
                         [3.0, 2.0, 1.0, 0.5], 1.5) == (FORWARD, LEFT, FORWARD, FORWARD)
    # an expert stop in the target ends what is known; a shorter future (trajectory end) too
    assert sr.cut_target([FORWARD, STOP, STOP, STOP], [FORWARD, STOP], [2.0, 1.8, 1.0, 1.0], 1.5) == \
        (FORWARD, STOP, STOP, STOP)
    assert sr.cut_target(fwd, [FORWARD], [2.0, 1.0], 1.5) == (FORWARD, STOP, STOP, STOP)


def _episode():
    # 12 forward steps of 0.25 m to z = -3 (the goal), then stop: state k is 3 - 0.25 k from the goal
    acts = [FORWARD] * 12 + [STOP]
    return Episode(episode_id="7", scene_id="s.glb", start_position=np.zeros(3), start_rotation=heading_to_quat(0.0),
                   goals=[Goal(np.array([0.0, 0, -3.0]))], instruction_text="walk down the corridor",
                   gt_actions=acts)


def _sample(step, target):
    return TrainSample("7", "s.glb", "walk down the corridor", step, tuple(target), ())


def test_relabel_cuts_expert_and_recovery_targets_on_the_replayed_trajectory(monkeypatch):
    from panovln_cli.sim import base

    monkeypatch.setattr(base, "SimulatorPerScenesDir", LineSims)
    cfg = load_config("smoke/train-tiny", [f"policy.horizon={H}"]).config
    ep = _episode()
    acts = ep.gt_actions
    samples = [_sample(0, acts[0:4]),  # 3.0 m … 2.25 m: unchanged
               _sample(4, acts[4:8]),  # 2.0, 1.75, 1.5 (inside): forward forward stop stop
               _sample(8, acts[8:12]),  # 1.0 m: all stop
               _sample(4, [LEFT, FORWARD, FORWARD, FORWARD])]  # a recovery label that leaves the trajectory
    out, counts = sr.relabel_stop_region([ep], samples, cfg.sim, 1.5)
    assert [s.target for s in out] == [(FORWARD,) * 4, (FORWARD, FORWARD, STOP, STOP), (STOP,) * 4,
                                       (LEFT, FORWARD, FORWARD, FORWARD)]
    assert counts == {"changed": 2, "first_action_stop": 1, "samples": 4}
    assert [s.step for s in out] == [0, 4, 8, 4] and out[0] is samples[0]  # states and order kept
    again, c2 = sr.relabel_stop_region([ep], out, cfg.sim, 1.5)
    assert [s.target for s in again] == [s.target for s in out] and c2["changed"] == 0  # idempotent
    with pytest.raises(DataError, match="unknown"):
        sr.relabel_stop_region([ep], [TrainSample("8", "s.glb", "x", 0, (FORWARD,) * 4, ())], cfg.sim, 1.5)


def test_a_radius_outside_the_success_distance_is_refused():
    ok = load_config("smoke/train-tiny", ["train.stop_radius_m=1.5"]).config
    sr.check_stop_radius(ok)
    bad = load_config("smoke/train-tiny", ["train.stop_radius_m=3.0"]).config
    with pytest.raises(ConfigError) as e:
        sr.check_stop_radius(bad)
    assert e.value.where == "train.stop_radius_m" and "success_distance" in e.value.fix
    assert load_config("smoke/train-tiny").config.train.stop_radius_m is None  # off by default

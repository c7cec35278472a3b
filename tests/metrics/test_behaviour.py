"""Navigator behaviour: bootstrap intervals, stop precision/recall, collisions."""

import numpy as np
import pytest

from panovln_cli.metrics.behaviour import behaviour_summary, bootstrap_interval


def _rec(success, stop, ne, os_, spl=0.0, coll=0, steps=10, calls=2):
    return {"success": success, "stop_called": stop, "ne": ne, "os": os_, "spl": spl, "collisions": coll,
            "actions": [1] * steps, "plans": [{}] * calls}


def test_bootstrap_interval_brackets_the_mean_and_is_seeded():
    x = np.r_[np.ones(30), np.zeros(30)]
    lo, hi = bootstrap_interval(x)
    assert lo < 0.5 < hi and lo > 0.3 and hi < 0.7
    assert bootstrap_interval(x) == (lo, hi)  # seeded
    assert bootstrap_interval(np.ones(10)) == (1.0, 1.0)
    assert np.isnan(bootstrap_interval([])[0])


def test_stop_precision_recall_and_collisions():
    recs = [_rec(True, True, 1.0, True, spl=0.8, coll=2),  # stopped at the goal
            _rec(False, True, 5.0, True, coll=4),  # passed the goal, stopped far away
            _rec(False, False, 7.0, False, coll=40, steps=500, calls=125),  # never stopped
            _rec(False, True, 6.0, False, coll=0)]
    b = behaviour_summary(recs)
    assert b.episodes == 4 and b.SR == 25.0 and pytest.approx(20.0) == b.SPL
    assert b.stop_rate == 75.0 and b.stop_precision == pytest.approx(100 / 3)
    assert b.stop_recall == 50.0  # 1 success of 2 episodes that came within 3 m
    assert b.median_collisions == 3.0 and b.steps == pytest.approx(132.5)
    assert b.exec_per_call == pytest.approx(530 / 131)
    assert b.SR_lo <= b.SR <= b.SR_hi

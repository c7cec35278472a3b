"""Bootstrap intervals per run and paired between runs, on runs whose answers are known by hand.

Hand reasoning behind the expected intervals (2000 resamples, seed 0, 95%: the 2.5% and 97.5%
quantiles of the resampled means):

* every episode succeeds: every resample has mean 100 → [100, 100];
* two episodes, one success: a resample's mean is 0, 50 or 100 with probability 1/4, 1/2, 1/4,
  so about 500 of 2000 resamples lie at each end and both quantiles sit inside them → [0, 100];
* one success in 20: a resample holds k ~ Binomial(20, 0.05) successes, mean 5k; P(k = 0) = 0.358
  (the 2.5% quantile is 0), P(k ≥ 4) = 0.016 < 0.025 < P(k ≥ 3) = 0.075 (the 97.5% quantile is
  k = 3) → [0, 15];
* paired, B = A: every difference is 0 → [0, 0]; A succeeds exactly where B fails on two
  episodes: differences +100 and −100, resampled means −100, 0, +100 → [−100, 100] around 0;
  A succeeds on 2 of 4 episodes where B fails on all: differences 100, 100, 0, 0; k ~ Bin(4, ½)
  with P(k = 0) = P(k = 4) = 1/16 > 2.5% → [0, 100] around 50.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from metrics.handmade_runs import record
from panovln_cli.errors import DataError
from panovln_cli.metrics import intervals
from panovln_cli.metrics.intervals import (
    INTERVAL_METRICS,
    Bootstrap,
    bootstrap_interval,
    paired_comparison,
    run_intervals,
)
from panovln_cli.metrics.nav import metrics_of_record

BOOT = Bootstrap()


def episodes(kinds: str, first_id: int = 1, scene: str = "synthetic/house_000.glb") -> list[dict]:
    """Per-episode metrics as ``recompute_run`` gives them (metrics + episode_id, scene, instruction)."""
    out = []
    for i, k in enumerate(kinds):
        r = record(first_id + i, k, scene=scene)
        out.append({"episode_id": r["episode_id"], "scene_id": r["scene_id"], "instruction": r["instruction"],
                    **metrics_of_record(r)})
    return out


def test_the_handmade_episodes_have_the_metrics_they_say():
    s, f, o, shifted, none = episodes("SFOs-")
    assert (s["os"], s["success"], s["spl"], s["ndtw"], s["sdtw"]) == (True, True, 1.0, 1.0, 1.0)
    assert (f["os"], f["success"], f["spl"], f["ndtw"], f["sdtw"]) == (False, False, 0.0, 1.0, 0.0)
    assert (o["os"], o["success"], o["spl"], o["sdtw"]) == (True, False, 0.0, 0.0)
    assert shifted["ndtw"] == pytest.approx(math.exp(-1)) and shifted["success"]
    assert none["ndtw"] is None and none["sdtw"] is None


def test_all_successes_give_100_100():
    ci = run_intervals(episodes("SSSSS"), BOOT)
    assert set(ci) == set(INTERVAL_METRICS) == {"OS", "SR", "SPL", "nDTW", "SDTW"}
    assert all(ci[m] == (100.0, 100.0) for m in INTERVAL_METRICS)
    fails = run_intervals(episodes("FFF"), BOOT)
    assert fails["SR"] == (0.0, 0.0) and fails["nDTW"] == (100.0, 100.0)


def test_two_episodes_one_success_spans_0_to_100():
    ci = run_intervals(episodes("SF"), BOOT)
    assert ci["SR"] == (0.0, 100.0) and ci["OS"] == (0.0, 100.0) and ci["SPL"] == (0.0, 100.0)
    assert ci["nDTW"] == (100.0, 100.0)  # both follow the reference exactly


def test_one_success_in_twenty_gives_0_to_15():
    ci = run_intervals(episodes("S" + "F" * 19), BOOT)
    assert ci["SR"] == pytest.approx((0.0, 15.0))
    assert ci["SDTW"] == pytest.approx((0.0, 15.0))  # SDTW = SR · nDTW, nDTW = 1


def test_ndtw_interval_over_the_episodes_with_a_reference():
    ci = run_intervals(episodes("sss--"), BOOT)
    assert ci["nDTW"] == pytest.approx((100 / math.e, 100 / math.e))  # the two '-' episodes are left out
    assert run_intervals(episodes("--"), BOOT)["nDTW"] is None  # no value: no interval (null in json)


def test_seeded_and_chunked_draws_are_the_same(monkeypatch):
    x = np.linspace(0.0, 1.0, 60) ** 2
    a = bootstrap_interval(x, seed=3)
    assert bootstrap_interval(x, seed=3) == a and bootstrap_interval(x, seed=4) != a
    monkeypatch.setattr(intervals, "_CHUNK", 7 * 60)  # 7 resamples per chunk
    assert bootstrap_interval(x, seed=3) == a
    assert Bootstrap(samples=500, seed=3).interval(x) == bootstrap_interval(x, samples=500, seed=3)
    with pytest.raises(ValueError, match="at least one resample"):
        Bootstrap(samples=0)
    with pytest.raises(ValueError, match="level"):
        Bootstrap(level=95)


def test_behaviour_reuses_the_same_bootstrap():
    from panovln_cli.metrics.behaviour import behaviour_summary

    kinds = "SFFSOFSFFFSS"
    b = behaviour_summary([record(i, k) for i, k in enumerate(kinds)])
    ci = run_intervals(episodes(kinds, first_id=0), BOOT)
    assert (b.SR_lo, b.SR_hi) == pytest.approx(ci["SR"]) and (b.SPL_lo, b.SPL_hi) == pytest.approx(ci["SPL"])


def test_the_cli_defaults_are_the_library_defaults():
    from panovln_cli.cli import metrics as cli_metrics

    assert (cli_metrics.RESAMPLES, cli_metrics.SEED) == (intervals.BOOTSTRAP_SAMPLES, intervals.BOOTSTRAP_SEED)


# ---- paired ----------------------------------------------------------------------------------

def test_paired_identical_runs_differ_by_0_0():
    a = episodes("SFSOFs")
    p = paired_comparison("A", a, "B", [dict(e) for e in a], BOOT)
    assert (p.episodes, p.dropped_a, p.dropped_b) == (6, 0, 0)
    assert all(p.diff[m] == 0.0 and p.ci[m] == (0.0, 0.0) for m in INTERVAL_METRICS)


def test_paired_a_succeeds_exactly_where_b_fails():
    p = paired_comparison("A", episodes("SF"), "B", episodes("FS"), BOOT)
    assert p.diff["SR"] == 0.0 and p.ci["SR"] == (-100.0, 100.0)
    assert p.diff["OS"] == 0.0 and p.ci["OS"] == (-100.0, 100.0)
    assert p.diff["nDTW"] == 0.0 and p.ci["nDTW"] == (0.0, 0.0)
    q = paired_comparison("A", episodes("SSFF"), "B", episodes("FFFF"), BOOT)
    assert q.diff["SR"] == 50.0 and q.ci["SR"] == (0.0, 100.0)
    assert q.diff["SPL"] == 50.0 and q.diff["OS"] == 50.0
    # B − A mirrors it
    assert paired_comparison("B", episodes("FFFF"), "A", episodes("SSFF"), BOOT).ci["SR"] == (-100.0, 0.0)


def test_paired_uses_the_shared_ids_only():
    a = episodes("SSFF", first_id=1)  # ids 1-4
    b = episodes("FFFFFF", first_id=3)  # ids 3-8
    p = paired_comparison("A", a, "B", b, BOOT)
    assert (p.episodes, p.dropped_a, p.dropped_b) == (2, 2, 4)
    assert p.diff["SR"] == 0.0  # ids 3 and 4: F − F
    j = p.to_json()
    assert list(j)[:5] == ["a", "b", "episodes", "dropped_a", "dropped_b"]
    assert j["SR"] == 0.0 and j["SR_ci"] == [0.0, 0.0]


def test_paired_errors():
    with pytest.raises(DataError) as e:
        paired_comparison("runs/a", episodes("SS", first_id=1), "runs/b", episodes("SS", first_id=10), BOOT)
    assert e.value.exit_code == 2 and "share no episode id" in str(e.value) and "runs/a" in str(e.value)
    with pytest.raises(DataError, match="name different episodes"):
        paired_comparison("A", episodes("SS"), "B", episodes("SS", scene="synthetic/house_001.glb"), BOOT)

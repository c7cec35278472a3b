"""Recipes of several runs (seeds): the mean, the run spread and the two-way bootstrap, known by hand.

Hand reasoning behind the expected values (2000 resamples, seed 0, 95%):

* a recipe of one run: the run draws are all that run, the episode draws are those of
  :func:`~panovln_cli.metrics.intervals.bootstrap_interval` → exactly the run's own interval;
* two identical runs: every run draw gives the same matrix → again the run's own interval, SD 0;
* run A succeeds on both episodes, run B fails on both: per-run SR 100 and 0, mean 50, sample SD
  sqrt((50² + 50²) / 1) = 70.71; the episodes do not matter, a resample's mean is 100, 50 or 0 as
  it draws AA, AB or BB (probability 1/4, 1/2, 1/4) → [0, 100];
* recipe A (two runs, every episode a success) minus recipe B (two runs, every episode a failure):
  every resample gives 100 − 0 → +100 [100, 100];
* one run against one run: the difference of the means over the same drawn episodes is the mean of
  the per-episode differences → exactly ``--paired``'s interval;
* Cochran's Q of runs [1100], [1000], [1110]: run counts C = 2, 1, 3, episode counts R = 3, 2, 1, 0,
  N = 6, Σ C² = Σ R² = 14 → Q = 2 · (3 · 14 − 36) / (3 · 6 − 14) = 3, p = exp(−3/2) (χ², 2 df);
  two runs that differ on b = 5 episodes one way and c = 1 the other: Q = McNemar's (b − c)² / (b + c) = 16/6.
"""

from __future__ import annotations

import json
import math

import pytest

from metrics.handmade_runs import make_run, record
from panovln_cli.cli import main
from panovln_cli.errors import DataError
from panovln_cli.metrics.intervals import Bootstrap, bootstrap_interval, paired_comparison, percent_values
from panovln_cli.metrics.recipes import (
    cochran_q,
    parse_group,
    recipe_comparison,
    recipe_summary,
    render_recipes,
)

BOOT = Bootstrap()


def eps(kinds: str, first: int = 1) -> list[dict]:
    return [record(first + i, k) for i, k in enumerate(kinds)]


def test_one_run_recipe_has_the_runs_own_interval():
    run = eps("SSFOFSFFSFOFSSFF")
    s = recipe_summary("r", [("a", run)], BOOT)
    for m in ("OS", "SR", "SPL"):
        assert s.ci[m] == bootstrap_interval(percent_values(run, m))
        assert s.per_run[m] == [pytest.approx(s.mean[m])] and s.sd[m] is None
    assert s.mean["SR"] == pytest.approx(100 * 6 / 16) and s.mean["OS"] == pytest.approx(100 * 8 / 16)
    assert (s.episodes, s.dropped) == (16, 0)


def test_identical_runs_add_no_spread():
    run = eps("SFSFFFSO")
    one = recipe_summary("r", [("a", run)], BOOT)
    two = recipe_summary("r", [("a", run), ("b", run)], BOOT)
    assert two.ci["SR"] == one.ci["SR"] and two.sd["SR"] == 0.0 and two.mean["SR"] == pytest.approx(37.5)


def test_runs_that_disagree_widen_the_interval_to_the_seeds():
    s = recipe_summary("r", [("a", eps("SS")), ("b", eps("FF"))], BOOT)
    assert s.per_run["SR"] == [100.0, 0.0] and s.mean["SR"] == 50.0
    assert s.sd["SR"] == pytest.approx(math.sqrt(2 * 50.0 ** 2))
    assert s.ci["SR"] == (0.0, 100.0)


def test_recipe_difference_by_hand():
    good, bad = [("a1", eps("SSS")), ("a2", eps("SSS"))], [("b1", eps("FFF")), ("b2", eps("FFF"))]
    d = recipe_comparison("good", good, "bad", bad, BOOT)
    assert (d.runs_a, d.runs_b, d.episodes) == (2, 2, 3)
    assert d.diff["SR"] == 100.0 and d.ci["SR"] == (100.0, 100.0)
    assert d.diff["OS"] == 100.0 and d.diff["nDTW"] == 0.0  # nDTW is 1 for both kinds (handmade_runs)


def test_one_run_against_one_run_is_the_paired_comparison():
    a, b = eps("SSFOFSFFSFOFSSFF"), eps("SFFFSSFOFFSFSFFS")
    d = recipe_comparison("A", [("a", a)], "B", [("b", b)], BOOT)
    p = paired_comparison("a", a, "b", b, BOOT)
    for m in ("OS", "SR", "SPL"):
        assert d.diff[m] == pytest.approx(p.diff[m])
        assert d.ci[m] == pytest.approx(p.ci[m], abs=1e-9)


def test_episodes_some_runs_lack_are_left_out_and_counted():
    s = recipe_summary("r", [("a", eps("SSF")), ("b", eps("SSFS"))], BOOT)
    assert (s.episodes, s.dropped) == (3, 1)
    assert s.per_run["SR"] == [pytest.approx(200 / 3), pytest.approx(200 / 3)]
    with pytest.raises(DataError, match="share no episode"):
        recipe_summary("r", [("a", eps("SS", first=1)), ("b", eps("SS", first=10))], BOOT)


def test_ndtw_skips_episodes_without_references():
    s = recipe_summary("r", [("a", eps("S-s"))], BOOT)
    assert s.mean["nDTW"] == pytest.approx(100 * (1 + math.exp(-1)) / 2)  # "-" has no nDTW
    assert s.mean["SR"] == pytest.approx(200 / 3)


@pytest.mark.parametrize("spec, why", [("runs/a,runs/b", "no NAME="), ("=runs/a", "no NAME="),
                                       ("base=", "no run"), ("base=runs/a,runs/a", "named twice")])
def test_bad_groups_are_refused(spec, why):
    with pytest.raises(DataError, match=why) as e:
        parse_group(spec)
    assert e.value.fix and "NAME=RUN" in e.value.fix


def test_parse_group():
    assert parse_group("base=runs/s42,runs/s43") == ("base", ["runs/s42", "runs/s43"])


def test_renderings_hold_every_recipe():
    base, lever = [("a", eps("SSF")), ("b", eps("SFF"))], [("c", eps("FFF"))]
    s = [recipe_summary("base", base, BOOT), recipe_summary("lever", lever, BOOT)]
    p = [recipe_comparison("base", base, "lever", lever, BOOT)]
    md = render_recipes(s, p, BOOT, "md")
    assert "| base | 2 | 3 | 50.0 [" in md and "66.7 / 33.3" in md and "| base − lever | 2 | 1 | 3 | +50.0 [" in md
    csv = render_recipes(s, p, BOOT, "csv")
    assert csv.splitlines()[0].startswith("recipe,runs,episodes,OS,OS_lo,OS_hi,OS_sd,OS_per_run,SR")
    obj = json.loads(render_recipes(s, p, BOOT, "json"))
    assert [r["recipe"] for r in obj["recipes"]] == ["base", "lever"] and obj["recipe_paired"][0]["SR"] == 50.0
    assert obj["recipes"][0]["SR_per_run"] == [pytest.approx(200 / 3), pytest.approx(100 / 3)]
    assert "runs (seeds) and episodes resampled" in obj["bootstrap"]["method"]
    assert r"\begin{tabular}" in render_recipes(s, p, BOOT, "latex")


def test_cli_seeds_mode(tmp_path, capsys):
    a1, a2 = make_run(tmp_path / "a1", "SSFF"), make_run(tmp_path / "a2", "SFFF")
    b1 = make_run(tmp_path / "b1", "FFFF")
    assert main(["metrics", "--seeds", f"base={a1},{a2}", f"lever={b1}", "--paired", "--format", "json",
                 "--out", str(tmp_path / "out")]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["recipes"][0]["runs"] == [a1, a2] and obj["recipes"][0]["SR"] == 37.5
    assert obj["recipe_paired"][0]["SR"] == 37.5 and obj["recipe_paired"][0]["runs_b"] == 1
    assert json.loads((tmp_path / "out" / "metrics.json").read_text()) == obj
    assert main(["metrics", "--seeds", f"base={a1},{a2}"]) == 0
    assert "50.0 / 25.0" in capsys.readouterr().out


def test_cli_seeds_errors(tmp_path, capsys):
    a1 = make_run(tmp_path / "a1", "SF")
    assert main(["metrics", "--seeds", a1]) == 2
    assert "NAME=RUN" in capsys.readouterr().err
    assert main(["metrics", "--seeds", f"x={a1}", f"x={a1}"]) == 2
    assert main(["metrics", "--seeds", f"x={a1}", "--behaviour"]) == 2
    assert main(["metrics", "--seeds", f"x={a1}", "--paired"]) == 2
    assert main(["metrics", "--seeds", f"x={tmp_path / 'missing'}"]) == 2


def test_same_runs_pairs_the_runs_of_an_evaluation_time_lever():
    """Two checkpoints with and without a lever that adds one success each: drawn jointly, every resample
    differs by exactly the lever's effect on the drawn episodes; drawn independently, the runs' own spread
    (one run far better than the other) widens the interval."""
    off = [("a", eps("SSSSFFFF")), ("b", eps("FFFFFFFF"))]
    on = [("a+", eps("SSSSSFFF")), ("b+", eps("SFFFFFFF"))]
    joint = recipe_comparison("on", on, "off", off, BOOT, same_runs=True)
    indep = recipe_comparison("on", on, "off", off, BOOT)
    assert joint.diff["SR"] == indep.diff["SR"] == pytest.approx(12.5)
    assert joint.same_runs and not indep.same_runs
    assert joint.ci["SR"][0] >= 0.0 and indep.ci["SR"][0] < 0.0
    assert (joint.ci["SR"][1] - joint.ci["SR"][0]) < (indep.ci["SR"][1] - indep.ci["SR"][0])
    with pytest.raises(DataError, match="same training runs"):
        recipe_comparison("on", on, "off", off[:1], BOOT, same_runs=True)


def test_cli_same_runs(tmp_path, capsys):
    a, b = make_run(tmp_path / "a", "SSFF"), make_run(tmp_path / "b", "SFFF")
    assert main(["metrics", "--seeds", f"x={a},{b}", f"y={b},{a}", "--paired", "--same-runs", "--format", "md"]) == 0
    assert "x − y (same runs)" in capsys.readouterr().out
    assert main(["metrics", "--seeds", f"x={a}", f"y={b}", "--same-runs"]) == 2  # needs --paired


def test_cochran_q_by_hand():
    q, df, p = cochran_q([[1, 1, 0, 0], [1, 0, 0, 0], [1, 1, 1, 0]])
    assert (q, df) == (3.0, 2) and p == pytest.approx(math.exp(-1.5))
    a = [1] * 5 + [0] + [1, 1, 0, 0]  # b = 5 episodes only run a solves, c = 1 only run b, 2 both, 2 neither
    b = [0] * 5 + [1] + [1, 1, 0, 0]
    q, df, p = cochran_q([a, b])
    assert df == 1 and q == pytest.approx(16 / 6) and p == pytest.approx(math.erfc(math.sqrt(16 / 12)))
    assert cochran_q([[1, 0, 1], [1, 0, 1]]) == (0.0, 1, 1.0)  # no episode splits the runs
    with pytest.raises(ValueError, match="0/1"):
        cochran_q([[0.5, 1.0], [1.0, 1.0]])
    with pytest.raises(ValueError, match="at least 2 runs"):
        cochran_q([[1, 0]])


def test_recipe_reports_whether_its_runs_differ():
    """SR and OS get Cochran's p (binary per episode), SPL none; one run has none."""
    s = recipe_summary("r", [("a", eps("SSFF")), ("b", eps("SFFF")), ("c", eps("SSSF"))], BOOT)
    assert s.differ_p["SR"] == pytest.approx(math.exp(-1.5)) and "SPL" not in s.differ_p
    assert recipe_summary("r", [("a", eps("SSFF"))], BOOT).differ_p["SR"] is None
    md = render_recipes([s], [], BOOT, "md")
    assert "runs differ p" in md and f"| {math.exp(-1.5):.3f} |" in md
    obj = json.loads(render_recipes([s], [], BOOT, "json"))["recipes"][0]
    assert obj["SR_differ_p"] == pytest.approx(math.exp(-1.5)) and "SPL_differ_p" not in obj
    assert render_recipes([s], [], BOOT, "csv").splitlines()[0].endswith(",OS_differ_p,SR_differ_p")

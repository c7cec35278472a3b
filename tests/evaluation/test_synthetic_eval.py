"""End to end on the embedded simulator and a small synthetic benchmark (slow: builds houses)."""

from __future__ import annotations

import json

import pytest

from panovln_cli.cli import main

pytestmark = pytest.mark.slow

SMALL = ["--set", "bench.houses_train=1", "--set", "bench.houses_val_unseen=2", "--set", "bench.episodes_per_house=6",
         "--set", "bench.val_seen_per_house=1", "--set", "sim.erp_height=32"]


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    d = tmp_path_factory.mktemp("syn")
    return d, ["--set", f"bench.synthetic_dir={d / 'data'}", *SMALL]


def summary(run):
    return json.loads((run / "summary.json").read_text())


def test_oracle_random_forward_and_metrics(work, capsys):
    d, flags = work
    res = {}
    for pol in ("oracle", "random", "forward"):
        out = d / pol
        assert main(["eval", "--bench", "synthetic", "--policy", pol, "--cge", "--out", str(out), *flags]) == 0
        res[pol] = summary(out)
    assert res["oracle"]["SR"] >= 98.0 and res["oracle"]["SPL"] >= 90.0
    assert res["random"]["SR"] < 50.0 and res["forward"]["SR"] < 50.0
    capsys.readouterr()
    assert main(["metrics", *(str(d / p) for p in res), "--format", "json", "--no-ci"]) == 0  # exactly §4.5
    cap = capsys.readouterr()
    assert json.loads(cap.out)["runs"] == list(res.values())
    assert "warning" not in cap.err


def test_workers_2_match_workers_1_in_episode_order(work):
    d, flags = work
    one, two = d / "w1", d / "w2"
    base = ["eval", "--policy", "random", "--fixed", "6", *flags]
    assert main([*base, "--workers", "1", "--out", str(one)]) == 0
    assert main([*base, "--workers", "2", "--out", str(two)]) == 0
    a, b = summary(one), summary(two)
    assert {k: v for k, v in a.items() if k != "run"} == {k: v for k, v in b.items() if k != "run"}
    ids = [json.loads(line)["episode_id"] for line in (two / "episodes.jsonl").read_text().splitlines()]
    assert ids == [json.loads(line)["episode_id"] for line in (one / "episodes.jsonl").read_text().splitlines()]
    assert not list(two.glob("episodes.rank-*.jsonl"))


def test_eager_rendering_renders_every_step_with_same_results(work):
    d, flags = work
    lazy, eager = d / "lazy", d / "eager"
    base = ["eval", "--policy", "oracle", "--episodes", "2", *flags]
    assert main([*base, "--out", str(lazy)]) == 0
    assert main([*base, "--set", "eval.render_on_demand=false", "--out", str(eager)]) == 0
    recs = [json.loads(x) for x in (eager / "episodes.jsonl").read_text().splitlines()]
    assert all(r["renders"] == len(r["positions"]) for r in recs)
    assert {k: v for k, v in summary(lazy).items() if k != "run"} == \
           {k: v for k, v in summary(eager).items() if k != "run"}

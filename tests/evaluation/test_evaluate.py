"""Run directories: records, summary, resume after a kill, ranks merged in episode order."""

from __future__ import annotations

import json

import pytest
from eval_fakes import PlaneSim, episodes

from panovln_cli.config import load_config
from panovln_cli.errors import ConfigError
from panovln_cli.evaluation import evaluate as ev
from panovln_cli.fileio import read_jsonl
from panovln_cli.metrics.nav import SUMMARY_KEYS, compare_metrics, metrics_of_record
from panovln_cli.rundir import read_records

TIMING = ("elapsed_s", "render_s")


@pytest.fixture
def fake(monkeypatch):
    eps = episodes(7)
    sims = []

    def sim(cfg, scenes_dir):
        s = PlaneSim()
        sims.append(s)
        return s

    monkeypatch.setattr(ev, "load_episodes", lambda cfg, progress=None, build=True: (eps[: cfg.bench.episodes or None], None))
    monkeypatch.setattr(ev, "build_simulator", sim)
    return eps, sims


def loaded(*over):
    return load_config(None, ["policy.name=oracle", *over])


def strip(rec):
    out = {k: v for k, v in rec.items() if k not in TIMING}
    out["plans"] = [{k: v for k, v in p.items() if k != "latency_s"} for p in rec["plans"]]
    return out


def test_single_run_writes_design_4_2_run_dir(fake, tmp_path):
    seen = []
    res = ev.evaluate(loaded(), tmp_path / "run", progress=lambda d, t, i: seen.append((d, t, i)))
    run = tmp_path / "run"
    for f in ("config.resolved.yaml", "meta.json", "episodes.jsonl", "summary.json"):
        assert (run / f).exists(), f
    summary = json.loads((run / "summary.json").read_text())
    assert tuple(summary) == SUMMARY_KEYS and summary["episodes"] == 7 and summary["SR"] == 100.0
    recs = list(read_jsonl(run / "episodes.jsonl"))
    assert [r["episode_id"] for r in recs] == [str(i) for i in range(7)]
    for r in recs:
        assert compare_metrics(r, metrics_of_record(r)) == []
        for p in r["plans"]:
            assert set(p) >= {"step", "actions", "uncertainty", "executed", "latency_s"}
    assert seen[-1][0] == 7 and seen[-1][1] == 7 and "SR 100.0" in seen[-1][2]
    assert res.summary.SR == 100.0 and res.done == 7
    assert fake[1][0].closed


def test_resume_after_torn_write_gives_same_summary(fake, tmp_path):
    run = tmp_path / "run"
    ev.evaluate(loaded("policy.name=random"), run)
    full_summary = (run / "summary.json").read_bytes()
    full = [strip(r) for r in read_jsonl(run / "episodes.jsonl")]
    # simulate a kill mid-record: keep 3 records and half of the 4th; the summary was never written
    lines = (run / "episodes.jsonl").read_text().splitlines(keepends=True)
    (run / "episodes.jsonl").write_text("".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    (run / "summary.json").unlink()
    ev.evaluate(loaded("policy.name=random"), run)
    assert (run / "summary.json").read_bytes() == full_summary
    assert [strip(r) for r in read_jsonl(run / "episodes.jsonl")] == full


def test_ranks_merge_in_episode_order_and_match_single(fake, tmp_path):
    single = tmp_path / "single"
    ev.evaluate(loaded("policy.name=random"), single)
    run = tmp_path / "ranks"
    r1 = ev.evaluate(loaded("policy.name=random"), run, environ={"RANK": "1", "WORLD_SIZE": "2"})
    assert r1.summary is None and not (run / "summary.json").exists()  # rank 0 still missing
    r0 = ev.evaluate(loaded("policy.name=random"), run, environ={"SLURM_PROCID": "0", "SLURM_NTASKS": "2"})
    assert r0.summary is not None
    recs = list(read_jsonl(run / "episodes.jsonl"))
    assert [r["episode_id"] for r in recs] == [str(i) for i in range(7)]
    a = json.loads((single / "summary.json").read_text())
    b = json.loads((run / "summary.json").read_text())
    assert {k: v for k, v in a.items() if k != "run"} == {k: v for k, v in b.items() if k != "run"}
    assert [strip(r) for r in recs] == [strip(r) for r in read_jsonl(single / "episodes.jsonl")]


def test_rerun_of_finished_run_runs_nothing(fake, tmp_path):
    run = tmp_path / "run"
    ev.evaluate(loaded(), run)
    n_sims = len(fake[1])
    ev.evaluate(loaded(), run)
    assert len(fake[1]) == n_sims  # no simulator was even built
    assert len(read_records(run)) == 7


def test_more_episodes_extends_the_run(fake, tmp_path):
    run = tmp_path / "run"
    ev.evaluate(loaded("bench.episodes=3"), run)
    assert json.loads((run / "summary.json").read_text())["episodes"] == 3
    ev.evaluate(loaded("bench.episodes=5"), run)
    assert json.loads((run / "summary.json").read_text())["episodes"] == 5


def test_other_config_into_same_out_is_refused(fake, tmp_path):
    run = tmp_path / "run"
    ev.evaluate(loaded("bench.episodes=2"), run)
    with pytest.raises(ConfigError, match="different configuration"):
        ev.evaluate(loaded("bench.episodes=2", "cge.strategy=fixed"), run)


def test_resume_ignores_sections_eval_never_reads_and_keys_added_at_their_default(fake, tmp_path):
    import yaml

    run = tmp_path / "run"
    ev.evaluate(loaded("bench.episodes=2"), run)
    # a build-data / training setting does not change an evaluation: resuming is fine
    ev.evaluate(loaded("bench.episodes=3", "train.seed=7"), run)
    # a run written before panovln grew a config key (absent from its file) resumes at the default
    p = run / "config.resolved.yaml"
    old = yaml.safe_load(p.read_text())
    del old["cge"]["budget"]
    p.write_text(yaml.safe_dump(old))
    ev.evaluate(loaded("bench.episodes=3"), run)
    with pytest.raises(ConfigError, match="cge.budget"):  # ... but not at another value
        ev.evaluate(loaded("bench.episodes=3", "cge.budget=2.0"), run)


def test_habitat_import_failure_gives_the_one_conda_line(monkeypatch):
    from panovln_cli.errors import MissingDependencyError
    from panovln_cli.sim import base as sim_base
    from panovln_cli.sim.habitat_config import INSTALL

    def broken(sim_cfg, **kw):
        raise ImportError("libEGL.so.1: cannot open shared object file", name="habitat_sim._ext")

    monkeypatch.setattr(sim_base, "make_simulator", broken)
    with pytest.raises(MissingDependencyError) as e:
        ev.build_simulator(load_config("base/cpu", ["sim.backend=habitat"]).config.sim, None)
    assert INSTALL in str(e.value) and "--bench synthetic" in str(e.value)

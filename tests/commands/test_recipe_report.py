"""``commands/recipe_report.sh``: recipes of several runs on a larger held-out split, for real, on a seconds-scale
benchmark: reference policies as runs, the N-house val_unseen built on first use (its first house the default's),
the recipes table with intervals, Cochran's Q and the paired rows, a rerun that skips every evaluation, and bad
input refused with exit 2 before any work."""

from __future__ import annotations

import gzip
import json
import subprocess
from pathlib import Path

from commands.test_cpu_paper import ROOT, _env

SCRIPT = ROOT / "commands" / "recipe_report.sh"


def _run(env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(SCRIPT)], env=env, cwd=ROOT, capture_output=True, text=True, timeout=1800)


def _episodes(bench: Path, split: str) -> list[dict]:
    return json.loads(gzip.open(bench / "episodes" / split / f"{split}.json.gz").read())["episodes"]


def test_recipes_are_evaluated_on_the_larger_split_and_compared(tmp_path):
    big = tmp_path / "bench-unseen2"
    env = _env(tmp_path, RECIPES="ref=policy:forward,policy:random oracle=policy:oracle", HOUSES="2",
               BENCH_DIR=str(big), EPISODES="0")
    res = _run(env)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    out = Path(env["OUT"])
    evals = sorted(p.name for p in (out / "evals").iterdir())
    assert evals == ["policy-forward", "policy-oracle", "policy-random"]
    manifest = json.loads((big / "manifest.json").read_text())
    assert manifest["splits"]["val_unseen"]["houses"] == 2
    n = len(_episodes(big, "val_unseen"))
    assert n == 8  # 4 episodes in each of the 2 held-out houses
    records = [json.loads(x) for x in (out / "evals" / "policy-oracle" / "episodes.jsonl").read_text().splitlines()]
    assert len(records) == n
    report = (out / "report.md").read_text()
    assert "runs differ p" in report and "| ref | 2 | 8 |" in report and "| oracle | 1 | 8 |" in report
    assert "ref − oracle" in report

    # the default benchmark's held-out house is the larger split's first: same scene, same episodes
    subprocess.run(["panovln", "build-data", "--synthetic-bench", "--out", str(tmp_path / "bench"),
                    *env["BENCH_SETS"].split()], env=env, cwd=ROOT, check=True, capture_output=True)
    first = _episodes(tmp_path / "bench", "val_unseen")
    assert [e["instruction"]["instruction_text"] for e in first] == \
        [e["instruction"]["instruction_text"] for e in _episodes(big, "val_unseen")[: len(first)]]
    scene = first[0]["scene_id"].split("/")[-1]
    assert (tmp_path / "bench" / "scenes" / "synthetic" / scene).read_bytes() == \
        (big / "scenes" / "synthetic" / scene).read_bytes()

    stamps = {p: p.stat().st_mtime for p in out.rglob("summary.json")}
    again = _run(env)
    assert again.returncode == 0 and again.stdout.count("skip: evaluation") == 3
    assert {p: p.stat().st_mtime for p in out.rglob("summary.json")} == stamps

    other = _run({**env, "EVAL_SETS": "--set cge.budget=2.0"})  # another setting in the same OUT
    assert other.returncode == 2 and "holds evaluations of another setting" in other.stderr
    assert {p: p.stat().st_mtime for p in out.rglob("summary.json")} == stamps


def test_bad_recipes_fail_before_any_work(tmp_path):
    for recipes, message in (("", "RECIPES is empty"), ("base", "is not NAME=RUN"),
                             ("a=policy:nonsense", "reference policies are"),
                             (f"a={tmp_path / 'missing'}", "not found"), ("a=policy:random a=policy:forward", "twice")):
        env = _env(tmp_path, RECIPES=recipes, HOUSES="2", BENCH_DIR=str(tmp_path / "never"))
        res = _run(env)
        assert res.returncode == 2 and message in res.stderr, (recipes, res.stderr)
    res = _run(_env(tmp_path, RECIPES="a=policy:random", HOUSES="twelve"))
    assert res.returncode == 2 and "whole number of held-out houses" in res.stderr
    res = _run(_env(tmp_path, RECIPES="a=policy:random", SPLIT="train"))
    assert res.returncode == 2 and "use val_unseen" in res.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "never").exists()

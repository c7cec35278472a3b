"""Paper table/figure presets (configs/tables/*) and command recipes (commands/*.sh).

Every table preset loads, says which table/row it is, and differs from its siblings in exactly
what its table varies; every recipe is a strict-mode bash script whose ``panovln`` calls use
subcommands and flags that exist (checked against ``panovln <cmd> --help``) and presets that
resolve — statically, and by running the recipes with a fake ``panovln`` that records each call,
which is then parsed by the real click command and loaded with the real config loader.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import stat
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

from config_helpers import flatten
from panovln_cli.config import load_config
from panovln_cli.config.loader import presets_root, resolve_preset_path
from panovln_cli.config.sections import cge as cge_mod
from panovln_cli.config.sections import data as data_mod
from panovln_cli.config.sections import eval as eval_mod
from panovln_cli.config.sections import policy as policy_mod
from panovln_cli.config.sections import robot as robot_mod
from panovln_cli.config.sections import train as train_mod

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = ROOT / "commands"
PANOVLN = Path(sys.executable).with_name("panovln")
MY_TABLES = ("main", "data-composition", "backbone", "geometry-encoder", "data-scale", "realworld")
CPU_PRESETS = {"tables/realworld/sim-rehearsal"}  # a CPU rehearsal of the robot protocol, not a paper number
IGNORED = {"name", "description", "policy.checkpoint"}


def preset_names(table: str) -> list[str]:
    base = presets_root() / "tables" / table
    return sorted(f"tables/{table}/{p.stem}" for p in base.glob("*.yaml"))


ALL = [n for t in MY_TABLES for n in preset_names(t)]


@cache
def cfg(name: str):
    return load_config(name).config


@cache
def flat(name: str) -> dict:
    return flatten(cfg(name))


def diff(a: str, b: str) -> set[str]:
    fa, fb = flat(a), flat(b)
    return {k for k in fa.keys() | fb.keys() if fa.get(k) != fb.get(k)} - IGNORED


# ---------------------------------------------------------------- presets
def test_every_table_has_presets():
    for t in MY_TABLES:
        assert preset_names(t), t


@pytest.mark.parametrize("name", ALL)
def test_preset_loads_and_describes_its_table(name):
    loaded = load_config(name)
    desc = loaded.config.description
    assert desc and "\n" not in desc and len(desc) <= 200, f"{name}: needs a short one-line description"
    assert re.search(r'(Table|Figure) "[^"]+"', desc), f"{name}: the description names no paper table/figure"
    default = str(presets_root() / "base" / "default.yaml")
    if name not in CPU_PRESETS:
        assert default in loaded.chain, f"{name}: paper-scale presets extend base/default"
        c = loaded.config
        assert c.sim.backend == "habitat" and c.bench.split == "val_unseen" and c.policy.name == "panovln"
    if loaded.config.policy.checkpoint:
        ck = loaded.config.policy.checkpoint
        assert ck.startswith("checkpoints/") and ck in desc, f"{name}: document the placeholder {ck}"


def eval_presets(table: str) -> list[str]:
    return [n for n in preset_names(table) if re.match(r"(r2r|rxr)-", n.rsplit("/", 1)[1])]


@pytest.mark.parametrize("table", ["main", "data-composition", "backbone", "geometry-encoder"])
def test_eval_presets_pair_a_training_preset(table):
    evals = eval_presets(table)
    assert evals
    for e in evals:
        bench, row = e.rsplit("/", 1)[1].split("-", 1)
        train = f"tables/{table}/{row}"
        assert cfg(e).bench.name == bench and cfg(e).policy.checkpoint
        assert cfg(train).policy.checkpoint is None, f"{train}: a training preset must not load a checkpoint"
        assert diff(e, train) <= {"bench.name", "policy.dtype"}, diff(e, train)
        assert cfg(e).policy.dtype == "bfloat16"
    rows = {e.rsplit("/", 1)[1].split("-", 1)[1] for e in evals}
    for row in rows:
        assert {f"tables/{table}/r2r-{row}", f"tables/{table}/rxr-{row}"} <= set(evals)


def test_main_table_uses_appendix_a_defaults():
    for name in (
        "tables/main/r2r-panovln",
        "tables/main/rxr-panovln",
        "tables/main/r2r-panovln-dagger-only",
        "tables/main/rxr-panovln-dagger-only",
    ):
        c = cfg(name)
        p, g, t = c.policy, c.policy.geometry, c.train
        assert (p.backbone, p.model_id) == ("qwen3_5", "Qwen/Qwen3.5-4B")
        assert p.horizon == policy_mod.PREDICTION_HORIZON == 18 and p.decoding == "greedy"
        assert tuple(p.current_erp_size) == policy_mod.CURRENT_ERP_SIZE
        assert tuple(p.history_erp_size) == policy_mod.HISTORY_ERP_SIZE
        assert p.pole_crop_deg == policy_mod.POLE_CROP_DEG
        assert (p.history_max_frames, p.history_window) == (
            policy_mod.HISTORY_MAX_FRAMES,
            policy_mod.HISTORY_WINDOW,
        )
        assert g.encoder == "panovggt" and tuple(g.input_size) == policy_mod.GEOMETRY_INPUT_SIZE
        assert (
            g.alpha == policy_mod.FUSION_ALPHA
            and g.group == 2
            and g.fusion_hidden == policy_mod.FUSION_HIDDEN
        )
        assert (c.cge.strategy, c.cge.budget, c.cge.min_execution) == (
            "cge",
            cge_mod.CGE_BUDGET,
            cge_mod.CGE_MIN_EXECUTION,
        )
        assert (t.vision_lr, t.language_lr, t.merger_lr, t.projector_lr) == (
            train_mod.VISION_LR,
            train_mod.LANGUAGE_LR,
            train_mod.LANGUAGE_LR,
            train_mod.LANGUAGE_LR,
        )
        assert (t.optimizer, t.fused, t.epochs, t.schedule) == ("adamw", True, 1, "cosine")
        assert (t.effective_batch, t.per_device_batch, t.grad_accum, t.expected_world_size) == (
            train_mod.EFFECTIVE_BATCH,
            4,
            4,
            8,
        )
        assert (t.warmup_ratio, t.weight_decay, t.max_grad_norm) == (
            train_mod.WARMUP_RATIO,
            train_mod.WEIGHT_DECAY,
            train_mod.MAX_GRAD_NORM,
        )
        assert (t.precision, t.seed, t.gradient_checkpointing) == ("bf16", train_mod.TRAIN_SEED, True)
        assert (c.data.sampling, c.data.stride) == ("decision", data_mod.SAMPLE_STRIDE)
        assert (c.eval.success_distance_m, c.eval.max_steps) == (
            eval_mod.SUCCESS_DISTANCE_M,
            eval_mod.MAX_EPISODE_STEPS,
        )
        assert c.bench.name == name.rsplit("/", 1)[1][:3]
    dagger = cfg("tables/main/panovln-dagger-only").train
    full = cfg("tables/main/panovln").train
    assert dagger.data == ["r2r:train", "rxr:train"] and dagger.dagger_rounds >= 1  # PanoVLN†
    assert full.data[:2] == ["r2r:train", "rxr:train"] and len(full.data) == 3 and full.dagger_rounds >= 1
    assert diff("tables/main/panovln", "tables/main/panovln-dagger-only") == {"train.data", "sim.scenes_dir"}
    build = cfg("tables/main/build-data")
    assert build.data.scenes == 800 and build.data.scenes * build.data.routes_per_scene >= 98_000
    assert build.data.scenes_dir == cfg("tables/main/panovln").sim.scenes_dir  # scene ids resolve in training
    assert full.data[2].startswith("data/panovln/")


def test_data_composition_rows_add_sources():
    rows = ["vlnce", "vlnce-dagger", "vlnce-dagger-panovln"]
    same = ["tables/main/base", "tables/main/panovln-dagger-only", "tables/main/panovln"]
    for row, ref in zip(rows, same):
        assert diff(f"tables/data-composition/{row}", ref) == set()
    t = [cfg(f"tables/data-composition/{r}").train for r in rows]
    assert [x.dagger_rounds > 0 for x in t] == [False, True, True]
    assert [len(x.data) for x in t] == [2, 2, 3]
    assert diff("tables/data-composition/vlnce", "tables/data-composition/vlnce-dagger") == {
        "train.dagger_rounds"
    }


def test_backbone_presets_differ_exactly_in_the_backbone():
    names = [f"tables/backbone/{r}" for r in ("qwen2.5-vl-7b", "qwen3-vl-4b", "qwen3.5-4b")]
    got = {(cfg(n).policy.backbone, cfg(n).policy.model_id) for n in names}
    assert got == {
        ("qwen2_5_vl", "Qwen/Qwen2.5-VL-7B-Instruct"),
        ("qwen3_vl", "Qwen/Qwen3-VL-4B-Instruct"),
        ("qwen3_5", "Qwen/Qwen3.5-4B"),
    }
    for a in names:
        for b in names:
            if a != b:
                assert diff(a, b) == {"policy.backbone", "policy.model_id"}, (a, b, diff(a, b))
    assert diff("tables/backbone/qwen3.5-4b", "tables/main/panovln") == set()  # the default backbone row


def test_geometry_presets_differ_only_in_the_encoder():
    rows = ["none", "unik3d", "da2", "dap", "panovggt"]
    names = [f"tables/geometry-encoder/{r}" for r in rows]
    assert [cfg(n).policy.geometry.encoder for n in names] == rows
    for n in names:
        d = diff(n, "tables/main/base")
        assert all(k.startswith("policy.geometry.") for k in d), (n, d)
        assert cfg(n).train.data == ["r2r:train", "rxr:train"] and cfg(n).train.dagger_rounds == 0
        assert cfg(n).cge.strategy == "cge"
    assert diff("tables/geometry-encoder/panovggt", "tables/main/base") == set()
    assert tuple(cfg("tables/geometry-encoder/dap").policy.geometry.input_size) == (1024, 512)  # ViT-L/16


def test_same_model_same_checkpoint_across_tables():
    def ck(n):
        return cfg(n).policy.checkpoint

    for b in ("r2r", "rxr"):
        full = ck(f"tables/main/{b}-panovln")
        assert (
            full
            == ck(f"tables/backbone/{b}-qwen3.5-4b")
            == ck(f"tables/data-composition/{b}-vlnce-dagger-panovln")
        )
        assert ck(f"tables/main/{b}-panovln-dagger-only") == ck(f"tables/data-composition/{b}-vlnce-dagger")
        assert ck(f"tables/data-composition/{b}-vlnce") == ck(f"tables/geometry-encoder/{b}-panovggt")
        # the geometry-free row is the CGE row of the execution-strategy table
        assert ck(f"tables/geometry-encoder/{b}-none") == ck("tables/cge-ablation/base")
    assert ck("tables/realworld/server") == ck("tables/main/r2r-panovln")


def test_data_scale_presets_differ_in_the_source():
    names = [f"tables/data-scale/{s}" for s in ("scalevln", "scalevln-rewrite", "panovln")]
    for n in names:
        c = cfg(n)
        assert (
            c.bench.name == "r2r" and c.train.dagger_rounds == 0 and c.policy.geometry.encoder == "panovggt"
        )
        assert (
            c.cge.strategy == "cge"
            and c.train.data[:2] == ["r2r:train", "rxr:train"]
            and len(c.train.data) == 3
        )
        assert c.replay.data_source
        assert diff(n, "tables/main/base") <= {
            "train.data",
            "replay.data_source",
            "sim.scenes_dir",
            "bench.name",
        }
    assert len({cfg(n).replay.data_source for n in names}) == 3
    rw = cfg("tables/data-scale/rewrite-scalevln").data
    assert rw.rewrite and rw.rewrite.startswith(cfg("tables/data-scale/scalevln").train.data[2])
    assert cfg("tables/data-scale/scalevln-rewrite").train.data[2].startswith("data/scalevln-rewrite/")


def test_realworld_presets():
    server = cfg("tables/realworld/server")
    assert server.policy.dtype == "bfloat16" and server.robot.token_env and server.cge.strategy == "cge"
    go2 = cfg("tables/realworld/go2")
    assert go2.robot.asynchronous is False  # synchronous execution (§4.3)
    assert go2.robot.token_env == server.robot.token_env  # the client sends the token the server expects
    assert (go2.robot.camera_width, go2.robot.camera_height) == robot_mod.CAMERA_SIZE
    assert go2.robot.setting is None  # per trial: --setting Hallway|Office|Campus (commands/table_realworld.sh)
    reh = cfg("tables/realworld/sim-rehearsal")
    assert reh.sim.camera_height_m == robot_mod.CAMERA_HEIGHT_M == 1.5
    assert reh.robot.sim_network_delay_s == pytest.approx(0.272)  # §4.3: mean network overhead per call
    assert reh.sim.backend == "mesh" and reh.bench.name == "synthetic"


# ---------------------------------------------------------------- command recipes
SCRIPTS = sorted(COMMANDS.glob("*.sh"))


@cache
def help_flags(cmd: str) -> frozenset[str]:
    out = subprocess.run(
        check=False, args=[str(PANOVLN), cmd, "--help"], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, f"panovln {cmd} --help failed: {out.stderr}"
    return frozenset(re.findall(r"(?<![\w-])(--?[A-Za-z][\w-]*)", out.stdout))


@cache
def subcommands() -> frozenset[str]:
    out = subprocess.run(
        check=False, args=[str(PANOVLN), "--help"], capture_output=True, text=True, timeout=60
    )
    body = out.stdout.split("Commands:", 1)[1]
    return frozenset(re.findall(r"^\s{2}([a-z][\w-]*)\s", body, flags=re.MULTILINE))


def panovln_calls(script: Path) -> list[list[str]]:
    """Literal tokens of every ``panovln`` call (continuations joined, comments dropped)."""
    text = re.sub(r"\\\n", " ", script.read_text())
    calls = []
    for line in text.splitlines():
        code = line.split(" #", 1)[0] if not line.lstrip().startswith("#") else ""
        for m in re.finditer(r"(?:^\s*|(?:;|&&|\|\||\||\(|\bexec|\bthen|\bdo)\s+)panovln\s+(.*)", code):
            try:
                toks = shlex.split(m.group(1), posix=True)
            except ValueError:
                toks = m.group(1).split()
            calls.append(toks)
    return calls


def test_there_are_recipes():
    names = {s.name for s in SCRIPTS}
    for n in (
        "table_main.sh",
        "table_data_composition.sh",
        "table_backbone.sh",
        "table_geometry_encoder.sh",
        "figure_data_scale.sh",
        "table_realworld.sh",
        "figure_uncertainty.sh",
        "smoke_pipeline.sh",
    ):
        assert n in names


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_recipe_is_strict_bash(script):
    assert os.stat(script).st_mode & stat.S_IXUSR, f"{script.name} is not executable"
    lines = script.read_text().splitlines()
    assert lines[0] == "#!/usr/bin/env bash"
    code = [ln.strip() for ln in lines if ln.strip() and not ln.strip().startswith("#")]
    assert "set -euo pipefail" in code
    first_call = next((i for i, ln in enumerate(code) if re.search(r"(^|\s)panovln\s", ln)), len(code))
    assert code.index("set -euo pipefail") < first_call
    res = subprocess.run(check=False, args=["bash", "-n", str(script)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_recipe_subcommands_flags_and_presets_exist(script):
    for toks in panovln_calls(script):
        if not toks or "$" in toks[0]:
            continue
        cmd = toks[0]
        assert cmd in subcommands(), f"{script.name}: unknown subcommand 'panovln {cmd}'"
        flags = help_flags(cmd)
        for i, tok in enumerate(toks[1:], 1):
            if tok.startswith("-") and "$" not in tok and not re.match(r"-?\d", tok[1:]):
                name = tok.split("=", 1)[0]
                assert name in flags, (
                    f"{script.name}: 'panovln {cmd} {name}' is not in 'panovln {cmd} --help'"
                )
            if tok in ("-c", "--config") and i + 1 < len(toks) and "$" not in toks[i + 1]:
                resolve_preset_path(toks[i + 1])


# ---- dry runs: the recipes with a fake panovln that records its argv
FAKE = r"""#!PYTHON
import json, os, sys
from pathlib import Path
args = sys.argv[1:]
with open(os.environ["FAKE_LOG"], "a") as f:
    f.write(json.dumps(args) + "\n")
out = args[args.index("--out") + 1] if "--out" in args else None
cmd = args[0] if args else ""
if out and cmd == "train":
    Path(out, "final").mkdir(parents=True, exist_ok=True)
elif out and cmd == "eval":
    Path(out).mkdir(parents=True, exist_ok=True)
    Path(out, "episodes.jsonl").write_text(json.dumps({"episode_id": "7"}) + "\n")
    Path(out, "summary.json").write_text("{}")
elif out and cmd == "serve-robot" and "--server" not in args:
    Path(out).mkdir(parents=True, exist_ok=True)
    Path(out, "TRIAL.jsonl").write_text("{}\n")
"""


def dry_run(tmp_path: Path, script: str, args: list[str], env: dict[str, str]) -> list[list[str]]:
    bindir = tmp_path / "bin"
    bindir.mkdir(exist_ok=True)
    fake = bindir / "panovln"
    fake.write_text(FAKE.replace("PYTHON", sys.executable))
    fake.chmod(0o755)
    log = tmp_path / "calls.jsonl"
    log.unlink(missing_ok=True)
    full_env = {
        **os.environ,
        "PATH": f"{bindir}{os.pathsep}{os.environ['PATH']}",
        "FAKE_LOG": str(log),
        "OUT": str(tmp_path / "out"),
        **env,
    }
    res = subprocess.run(
        check=False,
        args=["bash", str(COMMANDS / script), *args],
        env=full_env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert res.returncode == 0, f"{script} failed:\n{res.stdout}\n{res.stderr}"
    return [json.loads(line) for line in log.read_text().splitlines()]


def check_call(argv: list[str]) -> None:
    """Parse with the real click command (flags, types, choices) and load its config + --set."""
    from panovln_cli.cli.main import cli

    cmd = cli.get_command(None, argv[0])  # type: ignore[arg-type]
    assert cmd is not None, f"unknown subcommand {argv[0]}"
    ctx = cmd.make_context(argv[0], list(argv[1:]), resilient_parsing=False)
    config, overrides = ctx.params.get("config"), ctx.params.get("overrides") or ()
    if config or overrides:
        load_config(config, list(overrides))


DRY_RUNS = [
    ("table_main.sh", [], {"TRAIN": "1"}, {"train": 2, "eval": 4}),
    ("table_main.sh", ["--workers", "2"], {}, {"eval": 4}),
    ("table_data_composition.sh", [], {"TRAIN": "1", "TRAIN_ARGS": ""}, {"train": 3, "eval": 6}),
    ("table_backbone.sh", [], {}, {"eval": 6}),
    ("table_geometry_encoder.sh", [], {"TRAIN": "1"}, {"train": 5, "eval": 10}),
    (
        "figure_data_scale.sh",
        [],
        {"REWRITE": "1", "SCALES": "100 200"},
        {"build-data": 1, "train": 6, "eval": 6},
    ),
    ("figure_uncertainty.sh", [], {}, {"eval": 1, "replay": 1}),
    ("figure_turns.sh", [], {}, {"replay": 1}),
    ("table_realworld.sh", ["server"], {}, {"serve-robot": 1}),
    ("table_realworld.sh", ["trials", "trials.tsv"], {"SERVER_URL": "http://gpu:8765"}, {"serve-robot": 3}),
    ("smoke_pipeline.sh", [], {}, {"build-data": 2, "train": 1, "eval": 1, "replay": 3}),
    ("table_cge_ablation.sh", [], {}, {"eval": 12}),
    ("smoke_eval.sh", [], {}, {"eval": 9}),
    ("table_horizon_ablation.sh", [], {}, {"train": 14, "eval": 14}),
    ("table_sampling_ablation.sh", [], {}, {"train": 2, "eval": 2}),
    ("train_tiny.sh", [], {}, {"train": 1, "eval": 5}),  # behaviour cloning (the shipped checkpoint)
    ("train_tiny.sh", [], {"DAGGER": "1"}, {"train": 2, "eval": 5}),  # + one DAgger round
    ("train_torchrun.sh", [], {}, {"train": 1}),
]


@pytest.mark.parametrize("script,args,env,counts", DRY_RUNS, ids=lambda v: v if isinstance(v, str) else None)
def test_recipe_dry_run(tmp_path, script, args, env, counts):
    (tmp_path / "trials.tsv").write_text(
        "# setting\tinstruction\nHallway\tWalk down the hall and stop at the door."
        "\nOffice\tEnter the office.\n\nCampus\tCross the plaza.\n"
    )
    calls = dry_run(tmp_path, script, args, env)
    seen: dict[str, int] = {}
    for argv in calls:
        seen[argv[0]] = seen.get(argv[0], 0) + 1
        check_call(argv)
    for cmd, n in counts.items():
        assert seen.get(cmd) == n, f"{script}: expected {n} 'panovln {cmd}' calls, got {seen}"
    if script == "table_main.sh" and env.get("TRAIN"):
        evals = [a for a in calls if a[0] == "eval"]
        assert all("--checkpoint" in a for a in evals)  # the freshly trained checkpoint
    if script == "figure_data_scale.sh":
        datas = [a[a.index("--set") + 1] for a in calls if a[0] == "train"]
        assert any("@100" in d for d in datas) and any("@200" in d for d in datas)


# ---- real runs on the CPU (slow)
def _real_env(tmp_path: Path, **extra: str) -> dict[str, str]:
    return {
        **os.environ,
        "PATH": f"{PANOVLN.parent}{os.pathsep}{os.environ['PATH']}",
        "OUT": str(tmp_path / "out"),
        **extra,
    }


@pytest.mark.slow
def test_smoke_pipeline_end_to_end(tmp_path):
    env = _real_env(tmp_path, BENCH_DIR=str(tmp_path / "bench"), STEPS="2", TRAIN_EPISODES="2", EPISODES="2")
    res = subprocess.run(
        check=False,
        args=["bash", str(COMMANDS / "smoke_pipeline.sh")],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=1800,
    )
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    out = tmp_path / "out"
    summary = json.loads((out / "eval" / "summary.json").read_text())
    assert summary["episodes"] == 2
    metrics = json.loads((out / "eval" / "metrics.json").read_text())["runs"][0]
    assert metrics["SR"] == pytest.approx(summary["SR"]) and metrics["episodes"] == 2
    for f in ("uncertainty.png", "uncertainty.csv", "turns.png", "turns.csv"):
        assert (out / "figures" / f).stat().st_size > 0
    assert list((out / "figures").glob("episode-*/topdown.png"))
    assert (out / "data" / "stats.json").is_file() and (out / "train" / "final").is_dir()


@pytest.mark.slow
def test_realworld_rehearsal_one_trial(tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = _real_env(tmp_path, EPISODES="145", PORT=str(port))
    res = subprocess.run(
        check=False,
        args=["bash", str(COMMANDS / "table_realworld.sh"), "rehearsal"],
        env=env,
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=900,
    )
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    doc = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert len(doc["trials"]) == 1 and doc["mean"]["Calls"] >= 1 and doc["mean"]["Time"] > 0
    # the paper's 272 ms network overhead per call is inside every request-response interval
    assert doc["mean"]["Wait"] > 0


def test_table_recipe_trains_once_and_evaluates_the_last_dagger_round(tmp_path):
    dagger = tmp_path / "out" / "train-panovln" / "dagger-r1" / "final"
    dagger.mkdir(parents=True)
    calls = dry_run(tmp_path, "table_main.sh", [], {"TRAIN": "1", "TRAIN_ARGS": ""})
    assert [a[2] for a in calls if a[0] == "train"] == [
        "tables/main/panovln-dagger-only",
        "tables/main/panovln",
    ]
    evals = {a[2]: a[a.index("--checkpoint") + 1] for a in calls if a[0] == "eval"}
    assert evals["tables/main/r2r-panovln"] == str(dagger)
    assert evals["tables/main/rxr-panovln-dagger-only"].endswith("train-panovln-dagger-only/final")
    again = dry_run(tmp_path, "table_main.sh", [], {"TRAIN": "1", "TRAIN_ARGS": ""})
    assert not [a for a in again if a[0] == "train"]  # finished trainings are not started again

"""Presets that only restated a CLI flag were removed (issue 17); their table rows stay reproducible.

For every removed preset, ``REMOVED`` holds what its recipe now runs instead (a remaining preset plus
flags) and the values it resolved to where it differed from that preset — captured with
``load_config(old).config.model_dump()`` before the files were deleted. The tests check that the
recipe's preset + flags, parsed by the real click command exactly as ``panovln`` would, resolve to
those values and to nothing else different, and that the recipes issue exactly these calls.
"""

from __future__ import annotations

import importlib

import pytest

from config_helpers import flatten
from panovln_cli.config import load_config
from panovln_cli.config.loader import ConfigError, presets_root, resolve_preset_path
from test_presets_tables import dry_run

CGE = "tables/cge-ablation/base"
HORIZON = "tables/horizon-ablation/base"
GO2 = "tables/realworld/go2"
STRATEGY = {  # row -> (flags, the removed preset's values besides bench.name)
    "fixed-1": (["--fixed", "1"], {"cge.strategy": "fixed", "cge.fixed_k": 1}),
    "fixed-6": (["--fixed", "6"], {"cge.strategy": "fixed"}),  # fixed_k 6 is the default
    "fixed-12": (["--fixed", "12"], {"cge.strategy": "fixed", "cge.fixed_k": 12}),
    "fixed-18": (["--fixed", "18"], {"cge.strategy": "fixed", "cge.fixed_k": 18}),
    "random": (["--random", "--set", "cge.random_max=18"], {"cge.strategy": "random", "cge.random_max": 18}),
    "cge": (["--cge"], {}),  # B = 1.2, E_min = 4 are the defaults
}

# removed preset -> (command, replacement preset, flags, {dotted key: the removed preset's value})
REMOVED: dict[str, tuple[str, str, list[str], dict]] = {}
for _b in ("r2r", "rxr"):
    REMOVED[f"tables/cge-ablation/{_b}"] = ("eval", CGE, ["--bench", _b], {"bench.name": _b})
    for _row, (_flags, _vals) in STRATEGY.items():
        REMOVED[f"tables/cge-ablation/{_b}-{_row}"] = ("eval", CGE, ["--bench", _b, *_flags],
                                                       {"bench.name": _b, **_vals})
for _obs in ("erp", "perspective"):
    for _h in (1, 2, 4, 8, 12, 18, 24):
        _vals = {"policy.horizon": _h, "policy.observation": _obs}
        REMOVED[f"tables/horizon-ablation/{_obs}-h{_h}"] = (
            "train", HORIZON, ["--horizon", str(_h), "--observation", _obs], _vals)
for _s in ("Hallway", "Office", "Campus"):
    REMOVED[f"tables/realworld/go2-{_s.lower()}"] = (
        "serve-robot", GO2, ["--go2", "--instruction", "x", "--setting", _s], {"robot.setting": _s})

IGNORED = {"name", "description"}


def flat(cfg) -> dict:
    return flatten(cfg, IGNORED)


class _Loaded(Exception):
    pass


MODULE = {"eval": "eval_cmd", "train": "train", "serve-robot": "serve_robot"}


def resolve_argv(argv: list[str], monkeypatch):
    """The config ``panovln ARGV`` loads: the real click command up to its ``load`` call."""
    from panovln_cli.cli.main import cli

    mod = importlib.import_module(f"panovln_cli.cli.{MODULE[argv[0]]}")
    real = mod.load

    def capture(config, overrides, extra=None):
        raise _Loaded(real(config, overrides, extra))

    monkeypatch.setattr(mod, "load", capture)
    cmd = cli.get_command(None, argv[0])  # type: ignore[arg-type]
    with pytest.raises(_Loaded) as got:
        cmd.main(args=list(argv[1:]), prog_name="panovln", standalone_mode=False)
    return got.value.args[0].config


def test_the_removed_presets_are_gone_and_their_replacements_exist():
    for old, (_cmd, preset, _flags, _vals) in REMOVED.items():
        assert not (presets_root() / f"{old}.yaml").exists(), old
        with pytest.raises(ConfigError):
            resolve_preset_path(old)
        resolve_preset_path(preset)


@pytest.mark.parametrize("old", sorted(REMOVED))
def test_preset_plus_flags_resolve_like_the_removed_preset(old, monkeypatch):
    cmd, preset, flags, vals = REMOVED[old]
    got = flat(resolve_argv([cmd, "-c", preset, *flags], monkeypatch))
    want = {**flat(load_config(preset).config), **vals}
    assert got == want, {k: (got.get(k), want.get(k)) for k in got.keys() | want.keys() if got.get(k) != want.get(k)}


def test_horizon_eval_gets_the_trained_values(monkeypatch):
    """The recipe's eval passes --set for H and the observation, so it resolves like the old preset did."""
    for obs, h in (("perspective", 4), ("erp", 24)):
        argv = ["eval", "-c", HORIZON, "--set", f"policy.horizon={h}", "--set", f"policy.observation={obs}",
                "--bench", "r2r", "--split", "val_unseen", "--fixed", "6"]
        c = resolve_argv(argv, monkeypatch)
        assert (c.policy.horizon, c.policy.observation, c.cge.strategy, c.cge.fixed_k) == (h, obs, "fixed", 6)
        assert flat(c) == {**flat(load_config(HORIZON).config), "policy.horizon": h, "policy.observation": obs,
                           "bench.name": "r2r"}


def _calls(tmp_path, script, args=(), env=None):
    return dry_run(tmp_path, script, list(args), env or {})


def _after(argv: list[str], preset: str) -> list[str]:
    """The flags of a recorded call that a removed preset's values depend on (no --out/--checkpoint)."""
    out, skip = [], False
    for tok in argv[1:]:
        if skip:
            skip = False
            continue
        if tok in ("--out", "--checkpoint", "--nproc-per-node", "--server-url", "--instruction"):
            skip = True
            continue
        out.append(tok)
    i = out.index("-c")
    assert out[i + 1] == preset, argv
    return out[:i] + out[i + 2:]


def test_cge_recipe_runs_each_row_with_its_flags(tmp_path):
    evals = [a for a in _calls(tmp_path, "table_cge_ablation.sh") if a[0] == "eval"]
    got = {a[a.index("--out") + 1].rsplit("/", 1)[1]: _after(a, CGE) for a in evals}
    want = {f"{b}-{row}": REMOVED[f"tables/cge-ablation/{b}-{row}"][2] for b in ("r2r", "rxr") for row in STRATEGY}
    assert got == want


def test_horizon_recipe_trains_and_evaluates_each_point_with_its_flags(tmp_path):
    calls = _calls(tmp_path, "table_horizon_ablation.sh", env={"NPROC": "1"})
    trains = {a[a.index("--out") + 1].rsplit("/", 1)[1]: _after(a, HORIZON) for a in calls if a[0] == "train"}
    evals = {a[a.index("--out") + 1].split("/")[-2]: _after(a, HORIZON) for a in calls if a[0] == "eval"}
    assert set(trains) == set(evals) == {k.rsplit("/", 1)[1] for k in REMOVED if k.startswith("tables/horizon")}
    for point, flags in trains.items():
        assert flags == REMOVED[f"tables/horizon-ablation/{point}"][2]
        obs, h = point.rsplit("-h", 1)
        assert evals[point] == ["--set", f"policy.horizon={h}", "--set", f"policy.observation={obs}",
                                "--bench", "r2r", "--split", "val_unseen", "--fixed", "6"]


def test_realworld_recipe_passes_the_setting(tmp_path):
    (tmp_path / "trials.tsv").write_text("hallway\tWalk.\nOFFICE\tEnter.\nCampus\tCross.\n")
    calls = _calls(tmp_path, "table_realworld.sh", ["trials", "trials.tsv"])
    got = [_after(a, GO2) for a in calls if a[0] == "serve-robot"]
    assert got == [["--go2", "--setting", s] for s in ("Hallway", "Office", "Campus")]

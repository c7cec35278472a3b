"""Presets ship inside the wheel and work from an installed wheel, not only from the repo."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from panovln_cli.config import load_config
from panovln_cli.rundir import prepare_run_dir

REPO = Path(__file__).resolve().parents[1]


def test_wheel_ships_configs_and_presets_work_from_it(tmp_path):
    pytest.importorskip("hatchling")
    wheel_dir = tmp_path / "wheel"
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                          "-w", str(wheel_dir), str(REPO)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    (whl,) = wheel_dir.glob("panovln-*.whl")
    names = zipfile.ZipFile(whl).namelist()
    assert "panovln_cli/configs/base/default.yaml" in names
    site = tmp_path / "site"
    zipfile.ZipFile(whl).extractall(site)
    code = ("import panovln_cli, sys; from panovln_cli.config import list_presets, load_config, presets_root; "
            "assert str(presets_root()).startswith(sys.argv[1]), presets_root(); "
            "names = [p.name for p in list_presets()]; assert 'base/cpu' in names; "
            "print(load_config('base/cpu').config.policy.tiny)")
    env = {**os.environ, "PYTHONPATH": str(site)}
    res = subprocess.run([sys.executable, "-c", code, str(site)], capture_output=True, text=True, env=env,
                         cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "True"


def test_run_dir_gets_resolved_config_and_meta(tmp_path):
    import json

    import yaml

    loaded = load_config("base/cpu", ["cge.budget=1.7"])
    run = prepare_run_dir(tmp_path / "run", loaded, command=["panovln", "eval"])
    cfg = yaml.safe_load((run / "config.resolved.yaml").read_text())
    assert cfg["cge"]["budget"] == 1.7 and cfg["policy"]["horizon"] == 18
    meta = json.loads((run / "meta.json").read_text())
    for key in ("version", "git_revision", "command", "start_time", "host"):
        assert key in meta
    assert meta["command"] == ["panovln", "eval"] and meta["overrides"] == ["cge.budget=1.7"]
    # the resolved config loads back to the same values
    again = load_config(str(run / "config.resolved.yaml")).config
    assert again == loaded.config


def _requirement(name: str, extra: str | None = None):
    import tomllib
    from packaging.requirements import Requirement

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    deps = project["dependencies"] if extra is None else project["optional-dependencies"][extra]
    (req,) = [Requirement(d) for d in deps if Requirement(d).name == name]
    return req


def test_embreex_pinned_to_the_benchmarked_release_line():
    """embreex 2.17 measured ~10x slower than 4.4 for the same panorama: only the 4.x line is allowed."""
    from importlib.metadata import version

    spec = _requirement("embreex").specifier
    assert not spec.contains("2.17.7") and not spec.contains("3.0") and not spec.contains("5.0")
    assert spec.contains(version("embreex"), prereleases=True)  # the installed (benchmarked) one fits


def test_dev_extra_has_schemathesis_and_habitat_conda_line_lists_upstream_channels():
    assert _requirement("schemathesis", "dev").specifier.contains("4.32.5")
    text = (REPO / "README.md").read_text() + (REPO / "pyproject.toml").read_text()
    assert "-c aihabitat -c conda-forge" not in text and "-c conda-forge -c aihabitat" in text

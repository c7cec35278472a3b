import subprocess
import sys

import pytest
import yaml

from panovln_cli import __version__
from panovln_cli.cli import main
from panovln_cli.cli.main import SUBCOMMANDS

SEVEN = ["build-data", "train", "eval", "serve-robot", "replay", "metrics", "presets"]


def test_help_lists_the_seven_subcommands(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in SEVEN:
        assert name in out
    assert set(SUBCOMMANDS) == set(SEVEN)


def test_version(capsys):
    assert main(["--version"]) == 0
    assert __version__ in capsys.readouterr().out


def test_help_does_not_import_heavy_modules():
    code = ("import sys; from panovln_cli.cli import main; "
            "rc = main(['--help']); "
            "heavy = [m for m in ('torch', 'transformers', 'trimesh', 'embreex', 'habitat_sim', 'fastapi', 'cv2') "
            "if m in sys.modules]; print('HEAVY', heavy); sys.exit(rc)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0
    assert "HEAVY []" in out.stdout


@pytest.mark.parametrize("cmd", SEVEN)
def test_every_subcommand_has_help(cmd, capsys):
    args = [cmd, "--help"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "Usage" in out


@pytest.mark.parametrize("cmd", [c for c in SEVEN if c != "presets"])
def test_every_subcommand_takes_config_set_out(cmd, capsys):
    main([cmd, "--help"])
    out = capsys.readouterr().out
    assert "--config" in out and "--set" in out and "--out" in out


def test_bad_set_exits_2_and_names_section(capsys):
    rc = main(["eval", "--set", "nosuch.key=1"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "nosuch" in err and "policy" in err and "cge" in err


def test_unknown_option_is_usage_error(capsys):
    assert main(["eval", "--no-such-flag"]) == 2


def test_presets_list_and_show(capsys):
    assert main(["presets", "list"]) == 0
    out = capsys.readouterr().out
    assert "base/default" in out
    assert main(["presets", "show", "base/cpu", "--set", "cge.budget=2.5"]) == 0
    shown = yaml.safe_load(capsys.readouterr().out)
    assert shown["cge"]["budget"] == 2.5 and shown["policy"]["tiny"] is True


def test_debug_shows_traceback(capsys):
    rc = main(["--debug", "eval", "--set", "nosuch.key=1"])
    assert rc == 2
    assert "Traceback" in capsys.readouterr().err


def test_module_entry_point():
    out = subprocess.run([sys.executable, "-m", "panovln_cli", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and __version__ in out.stdout


def test_installed_console_script():
    from pathlib import Path

    script = Path(sys.executable).parent / "panovln"
    assert script.exists(), "install the package (pip install -e .) so the 'panovln' script exists"
    out = subprocess.run([str(script), "eval", "--set", "cge.budget=notanumber"], capture_output=True, text=True)
    assert out.returncode == 2 and "cge.budget" in out.stderr


def test_third_party_progress_bars_and_warnings_are_quiet_without_debug(monkeypatch):
    import importlib
    import warnings

    main_mod = importlib.import_module("panovln_cli.cli.main")

    for k in main_mod.QUIET_ENV:
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setenv("TRANSFORMERS_VERBOSITY", "info")  # the user's own setting wins
    import transformers  # noqa: F401  (already imported: the function tells it directly)

    with warnings.catch_warnings():
        main_mod.quiet_third_party()
        import os

        assert os.environ["HF_HUB_DISABLE_PROGRESS_BARS"] == "1"
        assert os.environ["TRANSFORMERS_VERBOSITY"] == "info"
        from transformers.utils import logging as tlog

        assert not tlog.is_progress_bar_enabled()
    tlog.enable_progress_bar()

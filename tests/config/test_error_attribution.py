"""Config errors name the layer that holds the bad value: the child file of an ``extends:`` chain,
or the command line for ``--set`` (issue 16, item 8)."""

from __future__ import annotations

import pytest

from panovln_cli.config import load_config
from panovln_cli.errors import ConfigError


def _files(tmp_path, parent: str, child: str):
    (tmp_path / "parent.yaml").write_text(parent)
    (tmp_path / "child.yaml").write_text("extends: parent.yaml\n" + child)
    return str(tmp_path / "child.yaml")


def test_section_error_from_the_child_file_names_the_child(tmp_path):
    child = _files(tmp_path, "bench:\n  split: val_seen\n", "bench:\n  min_geodesic_m: 30\n")
    with pytest.raises(ConfigError) as ei:
        load_config(child)
    assert ei.value.where == child
    assert f"[from {child}]" in str(ei.value) and "parent.yaml]" not in str(ei.value)


def test_set_error_is_attributed_to_the_command_line_not_default_yaml():
    with pytest.raises(ConfigError) as ei:
        load_config("base/cpu", ["bench.min_geodesic_m=30"])
    assert ei.value.where == "the command line (--set bench.min_geodesic_m=30)"
    assert "default.yaml" not in ei.value.where


def test_missing_extends_target_names_the_file_holding_the_extends(tmp_path):
    (tmp_path / "c.yaml").write_text("extends: nope.yaml\n")
    with pytest.raises(ConfigError) as ei:
        load_config(str(tmp_path / "c.yaml"))
    assert ei.value.where == str((tmp_path / "c.yaml").resolve()) and "extends: nope.yaml" in str(ei.value)


def test_errors_in_the_parent_still_name_the_parent(tmp_path):
    child = _files(tmp_path, "cge:\n  bogus: 1\n", "cge:\n  budget: 1.0\n")
    with pytest.raises(ConfigError) as ei:
        load_config(child)
    assert ei.value.where == str(tmp_path / "parent.yaml")

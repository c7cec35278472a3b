"""Broken checkpoint files and config files are bad input: a DataError/ConfigError naming the file (exit 2)."""

import shutil
from pathlib import Path

import pytest

from panovln_cli.config import load_config
from panovln_cli.errors import ConfigError, DataError
from panovln_cli.policy.model import PanoVLNPolicy

SHIPPED = Path(__file__).resolve().parents[2] / "checkpoints" / "tiny-synthetic"


@pytest.mark.parametrize("damage", ["truncate", "garbage", "missing"])
def test_corrupt_or_missing_weights_name_the_file(tmp_path, damage):
    if not SHIPPED.is_dir():
        pytest.skip("no shipped checkpoint in this tree")
    ck = tmp_path / "ck"
    shutil.copytree(SHIPPED, ck)
    w = ck / "model.safetensors"
    if damage == "truncate":
        w.write_bytes(w.read_bytes()[:1000])
    elif damage == "garbage":
        w.write_bytes(b"\x00not a safetensors file" * 10)
    else:
        w.unlink()
    with pytest.raises(DataError) as e:
        PanoVLNPolicy.from_pretrained(str(ck))
    assert e.value.exit_code == 2 and "model" in str(e.value.where) and e.value.fix


def test_non_utf8_yaml_is_a_config_error(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_bytes("description: caf\xe9\n".encode("latin-1"))
    with pytest.raises(ConfigError) as e:
        load_config(str(p))
    assert e.value.exit_code == 2 and str(p) in str(e.value.where) and "UTF-8" in str(e.value)

import json
import math

import pytest

from panovln_cli import fileio as fio
from panovln_cli.errors import DataError


def test_atomic_json_roundtrip_with_infinity(tmp_path):
    p = fio.atomic_write_json(tmp_path / "a.json", {"ne": math.inf, "x": [1, 2]})
    assert "Infinity" in p.read_text()
    assert fio.read_json(p)["ne"] == math.inf
    g = fio.atomic_write_json(tmp_path / "a.json.gz", {"k": 1})
    assert fio.read_json(g) == {"k": 1}
    assert not list(tmp_path.glob(".*tmp"))


def test_read_json_errors_name_the_file(tmp_path):
    with pytest.raises(DataError, match="not found") as missing:
        fio.read_json(tmp_path / "missing.json")
    assert "check the path" in missing.value.fix
    with pytest.raises(DataError) as missing_log:
        list(fio.read_jsonl("no/such/trial.jsonl"))
    assert "relative to" in missing_log.value.fix  # a relative path says where it was looked for
    bad = tmp_path / "bad.json"
    bad.write_text("{nope")
    with pytest.raises(DataError) as e:
        fio.read_json(bad)
    assert str(bad) in str(e.value)


def test_jsonl_append_and_torn_tail_repair(tmp_path):
    p = tmp_path / "log.jsonl"
    with fio.JsonlAppender(p) as log:
        log.write({"i": 0})
        log.write({"i": 1})
    with open(p, "a") as f:
        f.write('{"i": 2, "trunc')  # a writer killed mid-record
    assert [r["i"] for r in fio.read_jsonl(p)] == [0, 1]
    with fio.JsonlAppender(p) as log:  # reopening repairs the torn tail, then appends
        log.write({"i": 3})
    assert [r["i"] for r in fio.read_jsonl(p)] == [0, 1, 3]
    assert all(json.loads(line) for line in p.read_text().splitlines())


def test_malformed_middle_line_is_an_error(tmp_path):
    p = tmp_path / "log.jsonl"
    p.write_text('{"a":1}\nxx\n{"a":2}\n')
    with pytest.raises(DataError, match="line 2"):
        list(fio.read_jsonl(p))


def test_atomic_writes_get_the_umask_mode_not_0600(tmp_path):
    import os
    import stat

    old = os.umask(0o022)
    try:
        fio._UMASK = None  # re-read it
        p = fio.atomic_write_json(tmp_path / "summary.json", {"a": 1})
        assert stat.S_IMODE(p.stat().st_mode) == 0o644  # readable by the group, like open() makes it
        with fio.JsonlAppender(tmp_path / "episodes.jsonl") as log:
            log.write({"a": 1})
        assert stat.S_IMODE((tmp_path / "episodes.jsonl").stat().st_mode) == 0o644
    finally:
        os.umask(old)
        fio._UMASK = None

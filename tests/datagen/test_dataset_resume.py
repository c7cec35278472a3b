"""build-data resume: a scene's finished work file is reused only when it is readable and of this config."""

from __future__ import annotations

import pytest

from panovln_cli.datagen import dataset as ds


@pytest.mark.parametrize("content,reused", [
    ('{"config_hash": "abc", "episodes": []}', True),
    ('{"config_hash": "other", "episodes": []}', False),
    ('{"config_hash": "ab', False),          # torn / not JSON: built again
    ('["not", "a", "dict"]', False),         # another format: built again, not an AttributeError
])
def test_work_file_reuse(tmp_path, content, reused):
    item = {"scene_id": "mp3d/abc"}
    f = tmp_path / "work" / "mp3d__abc.json"
    f.parent.mkdir()
    f.write_text(content)
    assert (ds._load_done(tmp_path, item, "abc") is not None) == reused


def test_other_errors_are_not_swallowed(tmp_path, monkeypatch):
    item = {"scene_id": "s"}
    (tmp_path / "work").mkdir()
    (tmp_path / "work" / "s.json").write_text("{}")

    def boom(path):
        raise RuntimeError("bug")

    monkeypatch.setattr(ds, "read_json", boom)
    with pytest.raises(RuntimeError):
        ds._load_done(tmp_path, item, "abc")

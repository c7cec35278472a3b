"""VLN-CE episode files (bench/format.py): round trips (R2R-CE and RxR-CE flavours), validation errors;
benchmark paths (bench/paths.py) and RxR-CE language selection through ``load_episodes(cfg)``."""

from __future__ import annotations

import gzip
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from panovln_cli.bench.format import Episode, Goal, gt_path_for, load_vocab, read_episodes, save_episodes
from panovln_cli.bench.paths import benchmark_paths
from panovln_cli.errors import DataError


def _raw(eid=1, **over):
    ep = {"episode_id": eid, "trajectory_id": 7, "scene_id": "mp3d/abc/abc.glb",
          "start_position": [1.0, 0.1, -2.0], "start_rotation": [0.0, 0.7071068, 0.0, 0.7071068],
          "info": {"geodesic_distance": 6.5}, "goals": [{"position": [3.0, 0.1, -5.0], "radius": 3.0}],
          "reference_path": [[1.0, 0.1, -2.0], [3.0, 0.1, -5.0]],
          "instruction": {"instruction_text": "walk to the sofa", "instruction_tokens": [5, 6, 0]}}
    ep.update(over)
    return ep


def _write(path, doc):
    path.parent.mkdir(parents=True, exist_ok=True)
    with gzip.open(path, "wt", encoding="utf-8") as f:
        json.dump(doc, f)
    return path


def test_r2r_round_trip_keeps_ids_vocab_gt_and_unknown_fields(tmp_path):
    vocab = {"word_list": ["<pad>", "<unk>", "walk"], "num_vocab": 3}
    p = _write(tmp_path / "val_unseen" / "val_unseen.json.gz",
               {"episodes": [_raw(1, custom={"a": 1}), _raw(2)], "instruction_vocab": vocab})
    _write(gt_path_for(p), {"1": {"actions": [1, 1, 2, 0], "locations": [[1, 0.1, -2]] * 4, "forward_steps": 2}})
    eps = read_episodes(p)
    assert [e.episode_id for e in eps] == ["1", "2"]
    assert eps[0].gt_actions == [1, 1, 2, 0] and len(eps[0].gt_locations) == 4
    assert eps[1].gt_actions is None
    assert eps[0].geodesic_distance == 6.5 and eps[0].instruction_tokens == [5, 6, 0]
    assert eps[0].reference_locations is eps[0].gt_locations
    assert eps[0].extra["custom"] == {"a": 1}
    assert load_vocab(p) == vocab
    out = tmp_path / "out" / "val_unseen.json.gz"
    ep_path, gt_path = save_episodes(out, eps, instruction_vocab=vocab)
    assert gt_path.name == "val_unseen_gt.json.gz"
    raw = json.loads(gzip.decompress(ep_path.read_bytes()))
    assert raw["episodes"][0]["episode_id"] == 1  # R2R-CE flavour keeps integer ids
    assert raw["episodes"][0]["custom"] == {"a": 1} and raw["instruction_vocab"] == vocab
    gt = json.loads(gzip.decompress(gt_path.read_bytes()))
    assert set(gt) == {"1"} and gt["1"]["forward_steps"] == 2
    again = read_episodes(ep_path)
    assert again[0].gt_actions == eps[0].gt_actions
    np.testing.assert_allclose(again[0].start_rotation, eps[0].start_rotation)


def test_rxr_flavour_string_ids_language_no_vocab(tmp_path):
    raw = _raw("rx-9", instruction={"instruction_text": "gehe zum Sofa", "language": "de-DE",
                                    "instruction_id": 44, "annotator_id": 3})
    p = _write(tmp_path / "val_unseen_guide.json.gz", {"episodes": [raw]})
    _write(tmp_path / "val_unseen_guide_gt.json.gz", {"rx-9": {"actions": [0], "locations": [[1, 0.1, -2]]}})
    (ep,) = read_episodes(p)
    assert ep.language == "de-DE" and ep.extra["instruction"]["instruction_id"] == 44
    assert ep.gt_actions == [0]
    assert load_vocab(p) is None
    ep_path, _ = save_episodes(tmp_path / "o" / "x_guide.json.gz", [ep])
    doc = json.loads(gzip.decompress(ep_path.read_bytes()))
    assert "instruction_vocab" not in doc and doc["episodes"][0]["episode_id"] == "rx-9"
    assert doc["episodes"][0]["instruction"]["annotator_id"] == 3
    assert (tmp_path / "o" / "x_guide_gt.json.gz").exists()


@pytest.mark.parametrize("mutate, field", [
    (lambda e: e.pop("scene_id"), "scene_id"),
    (lambda e: e.pop("goals"), "goals"),
    (lambda e: e.update(start_position=[1.0, float("nan"), 2.0]), "start_position"),
    (lambda e: e.update(start_position=[1.0, 2.0]), "start_position"),
    (lambda e: e.update(start_position="here"), "start_position"),
    (lambda e: e.update(start_rotation=[0.0, 0.0, 0.0, 2.0]), "start_rotation"),
    (lambda e: e.update(goals=[{"position": [1.0, float("inf"), 2.0]}]), "goals[0].position"),
    (lambda e: e.update(goals=[{"position": [1.0, 0.0, 2.0], "radius": -1}]), "goals[0].radius"),
    (lambda e: e.update(instruction={"instruction_tokens": [1]}), "instruction.instruction_text"),
    (lambda e: e.update(instruction={"instruction_text": 5}), "instruction.instruction_text"),
    (lambda e: e.update(reference_path=[[0, 0, 0], [0, "x", 0]]), "reference_path[1]"),
    (lambda e: e.update(info={"geodesic_distance": float("nan")}), "info.geodesic_distance"),
])
def test_bad_episode_names_file_id_and_field(tmp_path, mutate, field):
    bad = _raw(17)
    mutate(bad)
    p = _write(tmp_path / "s.json.gz", {"episodes": [_raw(3), bad]})
    with pytest.raises(DataError) as ei:
        read_episodes(p)
    msg = str(ei.value)
    assert str(p) in msg and "17" in msg and f"'{field}'" in msg and "fix:" in msg


def test_unknown_scene_rejected_when_scenes_dir_given(tmp_path):
    p = _write(tmp_path / "s.json.gz", {"episodes": [_raw(4)]})
    with pytest.raises(DataError, match="unknown scene"):
        read_episodes(p, scenes_dir=tmp_path / "scenes")
    assert read_episodes(p, scenes_dir=tmp_path / "scenes", check_scenes=False)
    (tmp_path / "scenes" / "mp3d" / "abc").mkdir(parents=True)
    (tmp_path / "scenes" / "mp3d" / "abc" / "abc.glb").write_bytes(b"x")
    assert read_episodes(p, scenes_dir=tmp_path / "scenes")[0].scene_id == "mp3d/abc/abc.glb"


def test_duplicate_ids_bad_gt_and_missing_files(tmp_path):
    p = _write(tmp_path / "s.json.gz", {"episodes": [_raw(1), _raw(1)]})
    with pytest.raises(DataError, match="not unique"):
        read_episodes(p)
    p = _write(tmp_path / "t.json.gz", {"episodes": [_raw(1)]})
    _write(tmp_path / "t_gt.json.gz", {"1": {"actions": [1, 7]}})
    with pytest.raises(DataError, match="action ids"):
        read_episodes(p)
    assert read_episodes(p, gt_path=None)[0].gt_actions is None
    with pytest.raises(DataError, match="ground-truth file not found"):
        read_episodes(p, gt_path=tmp_path / "nope_gt.json.gz")
    with pytest.raises(DataError, match="not found"):
        read_episodes(tmp_path / "missing.json.gz")
    _write(tmp_path / "u.json.gz", {"nothing": 1})
    with pytest.raises(DataError, match="no 'episodes' list"):
        read_episodes(tmp_path / "u.json.gz")


def test_save_is_deterministic_and_handles_string_ids(tmp_path):
    ep = Episode("a1", "s/s.glb", np.zeros(3), np.array([0, 0, 0, 1.0]), [Goal(np.ones(3))], "go",
                 gt_actions=[1, 0], gt_locations=[np.zeros(3), np.ones(3)], geodesic_distance=math.sqrt(3))
    a, _ = save_episodes(tmp_path / "a.json.gz", [ep])
    b, _ = save_episodes(tmp_path / "b.json.gz", [ep])
    assert a.read_bytes() == b.read_bytes()
    assert read_episodes(a)[0].episode_id == "a1"


def test_benchmark_paths(tmp_path):
    cfg = SimpleNamespace(name="r2r", split="val_unseen", data_dir=str(tmp_path / "data" / "datasets"),
                          synthetic_dir=str(tmp_path / "syn"))
    with pytest.raises(DataError) as ei:
        benchmark_paths(cfg)
    assert "R2R_VLNCE_v1-3_preprocessed/val_unseen/val_unseen.json.gz" in str(ei.value)
    assert "--bench synthetic" in str(ei.value)
    bp = benchmark_paths(cfg, check=False)
    assert bp.scenes_dir == tmp_path / "data" / "scene_datasets"
    rxr = benchmark_paths(SimpleNamespace(**{**vars(cfg), "name": "rxr"}), "val_seen", check=False)
    assert rxr.episodes.name == "val_seen_guide.json.gz" and rxr.gt.name == "val_seen_guide_gt.json.gz"
    syn = SimpleNamespace(**{**vars(cfg), "name": "synthetic"})
    with pytest.raises(DataError, match="build-data --synthetic-bench"):
        benchmark_paths(syn)
    _write(tmp_path / "syn" / "episodes" / "train" / "train.json.gz", {"episodes": []})
    bp = benchmark_paths(syn, "train")
    assert bp.scenes_dir == tmp_path / "syn" / "scenes" and bp.gt is None


def test_bench_languages_filters_rxr_episodes(tmp_path):
    """``bench.languages`` (issue 16 item 16): RxR-CE episodes of the listed languages, default all;
    an unknown language is a config error naming the field and the allowed values."""
    from panovln_cli.bench import load_episodes
    from panovln_cli.bench.paths import RXR_DIR
    from panovln_cli.config import load_config
    from panovln_cli.config.sections.bench import RXR_LANGUAGES
    from panovln_cli.errors import ConfigError

    assert RXR_LANGUAGES == ("en-IN", "en-US", "hi-IN", "te-IN")
    langs = ["en-US", "hi-IN", "en-IN", "te-IN", "en-US"]
    raws = [_raw(f"rx-{i}", instruction={"instruction_text": f"go {i}", "language": lang})
            for i, lang in enumerate(langs)]
    _write(tmp_path / RXR_DIR / "val_unseen" / "val_unseen_guide.json.gz", {"episodes": raws})
    base = ["bench.name=rxr", f"bench.data_dir={tmp_path}", "bench.split=val_unseen"]
    every, _ = load_episodes(load_config("base/cpu", base).config)
    assert [e.language for e in every] == langs  # default: all languages
    some, _ = load_episodes(load_config("base/cpu", base + ["bench.languages=[en-US,en-IN]"]).config)
    assert [e.episode_id for e in some] == ["rx-0", "rx-2", "rx-4"]
    first, _ = load_episodes(load_config("base/cpu", base + ["bench.languages=[en-US]", "bench.episodes=1"]).config)
    assert [e.episode_id for e in first] == ["rx-0"]
    with pytest.raises(ConfigError, match=r"bench\.languages.*en-IN, en-US, hi-IN, te-IN"):
        load_config("base/cpu", base + ["bench.languages=[en-GB]"])
    with pytest.raises(ConfigError, match=r"bench\.languages"):
        load_config("base/cpu", base + ["bench.languages=[]"])
    _write(tmp_path / RXR_DIR / "val_seen" / "val_seen_guide.json.gz", {"episodes": raws[:1]})
    with pytest.raises(DataError, match="en-US"):
        load_episodes(load_config("base/cpu", base + ["bench.split=val_seen", "bench.languages=[te-IN]"]).config)

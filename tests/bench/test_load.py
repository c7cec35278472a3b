"""``load_episodes(cfg, split)`` and the one synthetic rebuild rule (``ensure_synthetic_benchmark``):
eval, train, serve-robot and build-data see a benchmark directory the same way."""

from __future__ import annotations

import json

import pytest

from panovln_cli.bench import load_episodes, synthetic_status
from panovln_cli.bench.manifest import SYNTHETIC_VERSION, config_hash
from panovln_cli.config import load_config
from panovln_cli.errors import DataError


def _cfg(tmp_path, preset="base/cpu", *extra):
    return load_config(preset, [f"bench.synthetic_dir={tmp_path}", *extra]).config


def _manifest(tmp_path, **kw):
    doc = {"version": SYNTHETIC_VERSION, "config_hash": "0123456789abcdef", **kw}
    (tmp_path / "manifest.json").write_text(json.dumps(doc))
    return doc


def test_status_states_and_what_is_said(tmp_path):
    cfg = _cfg(tmp_path)
    st = synthetic_status(cfg)
    assert st.state == "missing" and st.builds and st.config_hash == config_hash(cfg)
    assert "first use" in st.notice() and str(tmp_path) in st.notice() and st.refusal() is None
    _manifest(tmp_path, version=SYNTHETIC_VERSION - 1)
    st = synthetic_status(cfg)
    assert st.state == "stale" and st.builds and "older generator" in st.notice() and "rebuilding" in st.notice()
    (tmp_path / "manifest.json").write_text(json.dumps({"config_hash": "0123456789abcdef"}))  # no version: stale
    assert synthetic_status(cfg).state == "stale"
    _manifest(tmp_path, config_hash=config_hash(cfg), houses={"train": [], "val_unseen": []})
    assert synthetic_status(cfg).state == "incomplete"  # this config's manifest, episode files missing
    _manifest(tmp_path)
    st = synthetic_status(cfg)
    assert st.state == "other" and not st.builds and st.notice() is None
    err = st.refusal()
    assert "other settings" in err.what and "0123456789abcdef" in err.what and config_hash(cfg) in err.what
    assert "bench.synthetic_dir=NEW_DIR" in err.fix and "build-data --synthetic-bench" in err.fix
    note = st.replacing_note()  # only the explicit build-data writes over it, and says so
    assert "other bench settings" in note and "rebuilding" in note and str(tmp_path) in note
    (tmp_path / "dataset.json").write_text("{}")
    assert synthetic_status(cfg).state == "dataset" and "build-data dataset" in synthetic_status(cfg).refusal().what


def test_eval_train_and_robot_refuse_a_benchmark_of_other_settings_alike(tmp_path):
    from panovln_cli.robot.launch import find_episode
    from panovln_cli.training.samples import load_training_episodes

    doc = _manifest(tmp_path)
    messages = []
    for call in (lambda: load_episodes(_cfg(tmp_path)),  # panovln eval, rank 0
                 lambda: load_episodes(_cfg(tmp_path), build=False),  # other ranks: at once, no wait
                 lambda: find_episode(_cfg(tmp_path), "1"),  # serve-robot --episode
                 lambda: load_training_episodes(_cfg(tmp_path, "base/cpu", "train.data=[synthetic:train]"))):
        with pytest.raises(DataError, match="other settings") as e:
            call()
        messages.append(e.value.what)
    assert len(set(messages)) == 1
    assert json.loads((tmp_path / "manifest.json").read_text()) == doc  # nothing written


def test_eval_cli_refusal_exits_2_before_a_run_directory(tmp_path, capsys):
    from panovln_cli.cli import main

    (tmp_path / "bench").mkdir()
    _manifest(tmp_path / "bench")
    out = tmp_path / "run"
    rc = main(["eval", "--policy", "oracle", "--episodes", "1", "--set", f"bench.synthetic_dir={tmp_path / 'bench'}",
               "--out", str(out)])
    assert rc == 2 and "other settings" in capsys.readouterr().err
    assert not out.exists()


def test_load_episodes_of_a_dataset_split_and_bench_episodes(tmp_path):
    import numpy as np

    from panovln_cli.bench.format import Episode, Goal, save_episodes

    eps = [Episode(str(i), "procedural/h.glb", np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]),
                   [Goal(np.ones(3))], f"go {i}") for i in range(1, 4)]
    save_episodes(tmp_path / "episodes" / "train" / "train.json.gz", eps)
    cfg = load_config("base/cpu", [f"bench.dataset={tmp_path}", "bench.split=train", "bench.episodes=2"]).config
    got, scenes = load_episodes(cfg)
    assert [e.episode_id for e in got] == ["1", "2"] and scenes == str(tmp_path / "scenes")
    with pytest.raises(DataError, match="no split 'val'"):
        load_episodes(cfg, "val")

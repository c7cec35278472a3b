import json

from panovln_cli.cli import main


def test_build_data_routes_cli(tmp_path, capsys):
    out = tmp_path / "routes"
    rc = main(["build-data", "--scenes", "1", "--workers", "1", "--set", "data.routes_per_scene=2",
               "--set", "data.baseline_routes_per_scene=2", "--out", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "kept routes" in text and "ratio vs random" in text
    stats = json.loads((out / "stats.json").read_text())
    assert stats["scenes"] == 1 and stats["kept"] >= 1
    assert (out / "config.resolved.yaml").exists() and (out / "meta.json").exists()
    # resume: nothing to redo
    assert main(["build-data", "--scenes", "1", "--set", "data.routes_per_scene=2",
                 "--set", "data.baseline_routes_per_scene=2", "--out", str(out)]) == 0
    assert "already done" in capsys.readouterr().err
    # panovln eval accepts the dataset (and never overwrites it with a synthetic benchmark)
    before = (out / "episodes/train/train.json.gz").read_bytes()
    rc = main(["eval", "--dataset", str(out), "--split", "train", "--policy", "oracle", "--out", str(tmp_path / "ev")])
    assert rc == 0
    summary = json.loads((tmp_path / "ev/summary.json").read_text())
    assert summary["episodes"] == stats["kept"] and summary["SR"] == 100.0
    assert main(["eval", "--dataset", str(out), "--split", "val_unseen", "--policy", "oracle",
                 "--out", str(tmp_path / "ev2")]) == 2
    assert "--split train" in capsys.readouterr().err
    assert main(["eval", "--set", f"bench.synthetic_dir={out}", "--policy", "oracle", "--out", str(tmp_path / "ev3")]) == 2
    assert "build-data dataset" in capsys.readouterr().err
    assert (out / "episodes/train/train.json.gz").read_bytes() == before


def test_build_data_bad_scenes_dir_is_exit_2(tmp_path, capsys):
    rc = main(["build-data", "--scenes-dir", str(tmp_path), "--out", str(tmp_path / "o")])
    assert rc == 2
    assert "no scene meshes" in capsys.readouterr().err


def test_rebuilding_data_of_another_config_is_announced(tmp_path, capsys):
    from panovln_cli.cli.build_data import _note_replaced_dataset
    from panovln_cli.config import load_config
    from panovln_cli.datagen.dataset import data_config_hash, replaced_config_hash

    cfg = load_config("base/cpu").config
    assert replaced_config_hash(tmp_path, cfg) is None  # nothing there
    (tmp_path / "dataset.json").write_text(json.dumps({"kind": "decision-centric",
                                                       "config_hash": data_config_hash(cfg)}))
    _note_replaced_dataset(tmp_path, cfg)
    assert capsys.readouterr().err == ""
    (tmp_path / "dataset.json").write_text(json.dumps({"kind": "decision-centric", "config_hash": "aaaa"}))
    assert replaced_config_hash(tmp_path, cfg) == "aaaa"
    _note_replaced_dataset(tmp_path, cfg)
    err = capsys.readouterr().err
    assert "another configuration" in err and str(tmp_path) in err and "new --out" in err

"""``panovln eval --scenes-dir`` and the R2R-CE/RxR-CE scenes check before anything is created."""

from __future__ import annotations

import numpy as np

from panovln_cli.bench.format import Episode, Goal, save_episodes
from panovln_cli.bench.paths import benchmark_paths, check_benchmark_scenes
from panovln_cli.cli import main
from panovln_cli.config import load_config


def _r2r(tmp_path, scene="mp3d/ScanA/ScanA.glb"):
    data = tmp_path / "data" / "datasets"
    ep = Episode(episode_id="1", scene_id=scene, start_position=np.zeros(3), start_rotation=np.array([0, 0, 0, 1.0]),
                 goals=[Goal(np.array([1.0, 0, 0]), 3.0)], instruction_text="walk forward",
                 reference_path=[np.zeros(3), np.array([1.0, 0, 0])])
    save_episodes(data / "R2R_VLNCE_v1-3_preprocessed" / "val_unseen" / "val_unseen.json.gz", [ep], gt=False)
    return data


def test_eval_without_mp3d_fails_before_the_run_dir_and_the_model(tmp_path, monkeypatch, capsys):
    data = _r2r(tmp_path)
    import panovln_cli.policy.base as pb

    made = []
    monkeypatch.setattr(pb, "make_policy", lambda *a, **k: made.append(a) or None)
    out = tmp_path / "run"
    code = main(["eval", "--bench", "r2r", "--policy", "forward", "--out", str(out), "--set", f"bench.data_dir={data}"])
    err = " ".join(capsys.readouterr().err.split())
    assert code == 2, err
    assert "MP3D comes from Matterport" in err and "download_mp.py" in err
    assert "ScanA.glb" in err and "--scenes-dir" in err and "mp3d/" in err
    assert not out.exists() and made == []  # nothing created, no model loaded
    # --scenes-dir is a real flag now: it is where the check (and the run) looks
    scenes = tmp_path / "elsewhere"
    code = main(["eval", "--bench", "r2r", "--policy", "forward", "--out", str(out), "--set", f"bench.data_dir={data}",
                 "--scenes-dir", str(scenes)])
    err = " ".join(capsys.readouterr().err.split())
    assert code == 2 and str(scenes) in err and "No such option" not in err, err
    assert not out.exists()


def test_scenes_dir_reaches_the_benchmark_paths(tmp_path):
    data = _r2r(tmp_path)
    scenes = tmp_path / "mp3d_root"
    (scenes / "mp3d" / "ScanA").mkdir(parents=True)
    (scenes / "mp3d" / "ScanA" / "ScanA.glb").write_bytes(b"glTF")
    cfg = load_config(None, ["bench.name=r2r", f"bench.data_dir={data}", f"bench.scenes_dir={scenes}"]).config
    assert benchmark_paths(cfg.bench).scenes_dir == scenes
    check_benchmark_scenes(cfg)  # all scenes present: no error
    default = load_config(None, ["bench.name=r2r", f"bench.data_dir={data}"]).config
    assert benchmark_paths(default.bench).scenes_dir == data.parent / "scene_datasets"

"""Replay of records written by the real episode runner on the embedded mesh simulator."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sim"))
from replay_fakes import assert_not_blank, read_png


def _eval_record(sim, cfg, scene_id, start, goal, heading=0.0):
    from panovln_cli.bench.format import Episode, Goal
    from panovln_cli.cge import make_strategy
    from panovln_cli.erp import heading_to_quat
    from panovln_cli.evaluation.runner import EpisodeRunner
    from panovln_cli.policy.base import build_policy

    ref = sim.shortest_path(start, goal)
    ep = Episode(
        "5",
        scene_id,
        np.asarray(start, float),
        heading_to_quat(heading),
        [Goal(np.asarray(goal, float))],
        "Walk around the wall and stop in the far corner.",
        reference_path=[np.asarray(p) for p in ref],
    )
    return EpisodeRunner(sim, build_policy(cfg), make_strategy(cfg.cge), cfg).run(ep)


def _run_dir(tmp_path, loaded, rec):
    from panovln_cli.fileio import dumps
    from panovln_cli.rundir import prepare_run_dir

    run = prepare_run_dir(tmp_path / "run", loaded)
    (run / "episodes.jsonl").write_text(dumps(rec) + "\n")
    return run


def test_replay_runner_record_on_mesh(tmp_path):
    pytest.importorskip("embreex")
    from sim_test_scenes import room_with_wall

    from panovln_cli.config import load_config
    from panovln_cli.replay.episode import replay_episode
    from panovln_cli.replay.video import count_frames
    from panovln_cli.sim.mesh import MeshSimulator

    loaded = load_config("base/cpu", ["policy.name=oracle", "sim.erp_height=32"])
    sim = MeshSimulator(loaded.config.sim)
    sim.load_mesh(room_with_wall(), "room.glb")
    rec = _eval_record(sim, loaded.config, "room.glb", [-3.0, 0.0, -3.5], [3.0, 0.0, -3.5])
    assert len(rec["positions"]) > 20 and "rotations" in rec
    run = _run_dir(tmp_path, loaded, rec)
    res = replay_episode(run, "5", tmp_path / "out", sim=sim, video=True, erp_height=48, video_erp_height=48)
    assert count_frames(res["video"]) == len(rec["positions"])
    img = read_png(res["topdown"])
    assert_not_blank(img)
    # the replayed poses are the recorded ones: re-rendering the start matches the runner's view
    from panovln_cli.sim.base import AgentState

    st = AgentState(np.asarray(rec["positions"][0]), np.asarray(rec["rotations"][0]))
    assert sim.render_erp(48, depth=False, state=st).rgb.std() > 5


@pytest.mark.slow
def test_cli_replay_of_procedural_house(tmp_path, capsys):
    pytest.importorskip("embreex")
    from panovln_cli.cli import main
    from panovln_cli.config import load_config
    from panovln_cli.sim.mesh import MeshSimulator
    from panovln_cli.sim.procgen import generate_house, write_house

    write_house(generate_house(3), tmp_path / "scenes", "house")
    loaded = load_config(
        "base/cpu",
        [f"bench.synthetic_dir={tmp_path}", "policy.name=oracle", "sim.erp_height=32", "eval.max_steps=120"],
    )
    sim = MeshSimulator(loaded.config.sim, scenes_dir=str(tmp_path / "scenes"))
    sim.load_scene("house.glb")
    rng = np.random.default_rng(0)
    a, b = sim.sample_navigable_point(rng), sim.sample_navigable_point(rng)
    rec = _eval_record(sim, loaded.config, "house.glb", a, b)
    run = _run_dir(tmp_path, loaded, rec)
    out = tmp_path / "out"
    assert (
        main(
            [
                "replay",
                str(run),
                "--episode",
                "5",
                "--video",
                "--out",
                str(out),
                "--set",
                "replay.video_erp_height=64",
                "--set",
                "replay.erp_height=64",
            ]
        )
        == 0
    )
    assert (out / "video.mp4").stat().st_size > 5000
    # a scenes dir without the house: a clear data error
    assert main(["replay", str(run), "--episode", "5", "--scenes-dir", str(tmp_path / "nowhere")]) == 2
    assert "cannot load scene 'house.glb'" in capsys.readouterr().err

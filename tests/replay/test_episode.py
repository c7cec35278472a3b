import pytest
from replay_fakes import FakeSim, assert_not_blank, make_record, make_run, read_png

from panovln_cli.errors import DataError
from panovln_cli.replay.episode import choose_markers, replay_episode
from panovln_cli.replay.video import count_frames
from panovln_cli.rundir import parse_record


def test_choose_markers_spreads_over_calls():
    rec = parse_record(make_record(), "t")
    idx = choose_markers(rec, 4)
    assert idx[0] == 0 and idx[-1] == len(rec.positions) - 1 and len(idx) == 4
    call_steps = {p["step"] for p in rec.plans} | {len(rec.positions) - 1}
    assert set(idx) <= call_steps
    assert choose_markers(rec, 4, steps=[5, 2]) == [2, 5]
    with pytest.raises(DataError, match="outside"):
        choose_markers(rec, 4, steps=[999])


def test_replay_episode_writes_all_files(tmp_path):
    run = make_run(tmp_path / "run")
    sim = FakeSim()
    res = replay_episode(run, "7", tmp_path / "out", sim=sim, video=True, video_erp_height=64, erp_height=64)
    for key in ("topdown", "strip", "case", "video"):
        assert res[key].is_file() and res[key].stat().st_size > 2_000
    for key in ("topdown", "strip", "case"):
        assert_not_blank(read_png(res[key]))
    n = len(make_record()["positions"])
    assert res["frames"] == n and count_frames(res["video"]) == n
    assert sim.renders == n + len(res["markers"])  # one render per frame + per marked still


def test_default_out_dir_and_no_video(tmp_path):
    run = make_run(tmp_path / "run")
    res = replay_episode(run, "7", sim=FakeSim(), erp_height=32)
    assert res["topdown"].parent == run / "replay" / "7" and "video" not in res


def test_missing_scene_is_data_error(tmp_path, fake_backend):
    run = make_run(tmp_path / "run", [make_record(scene="houses/missing.glb")])
    with pytest.raises(DataError, match="cannot load scene 'houses/missing.glb'") as e:
        replay_episode(run, "7", tmp_path / "out")
    assert "--scenes-dir" in e.value.fix and e.value.where.endswith("houses/missing.glb")


def test_scene_opened_through_run_backend(tmp_path, fake_backend):
    run = make_run(tmp_path / "run")
    res = replay_episode(run, "7", tmp_path / "out", scenes_dir=str(tmp_path), erp_height=32)
    assert res["strip"].is_file()

import numpy as np
from replay_fakes import FakeSim, is_blue, make_record

from panovln_cli.replay.poses import record_states
from panovln_cli.replay.topdown import MapRaster
from panovln_cli.replay.video import annotate_band, count_frames, frame_size, write_episode_video
from panovln_cli.rundir import parse_record


def _last_frame(path):
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path))
    meta = gen.__next__()
    w, h = meta["size"]
    last = None
    for buf in gen:
        last = np.frombuffer(buf, np.uint8).reshape(h, w, 3)
    return last


def test_frame_size_multiple_of_16():
    for h in (64, 100, 240, 480):
        w, fh = frame_size(h)
        assert w % 16 == 0 and fh % 16 == 0 and w >= 2 * h and fh > h
    assert frame_size(480) == (960, 640)


def test_mp4_frame_count_and_content(tmp_path):
    rec = parse_record(make_record(), "t")
    sim = FakeSim()
    states = record_states(rec)
    raster = MapRaster(
        sim.topdown_map(), rec.positions, rec.reference_locations, goal=rec.goal_position, max_size=40
    )
    frames = (sim.render_erp(64, state=s).rgb for s in states)
    seen = []
    res = write_episode_video(
        tmp_path / "v.mp4",
        rec,
        frames,
        [s.heading for s in states],
        raster,
        erp_height=64,
        fps=8,
        progress=lambda d, t, i: seen.append(d),
    )
    assert res["frames"] == len(rec.positions) == seen[-1]
    assert count_frames(res["path"]) == len(rec.positions)
    assert res["path"].stat().st_size > 5_000
    assert not list(tmp_path.glob(".*tmp*"))
    # the last frame's map inset (top-right) shows the executed path in blue
    last = _last_frame(res["path"])
    w, _ = res["size"]
    inset = last[4 : 4 + raster.size[1], w - 4 - raster.size[0] : w - 4]
    assert sum(is_blue(p) for p in inset.reshape(-1, 3)) > 20


def test_band_shows_plan_cells():
    rec = parse_record(make_record(), "t")
    band = annotate_band(480, 160, rec, 8, "CGE", 1.0)
    assert band.shape == (160, 480, 3)
    # the executed prefix cells are shaded light blue, the rest of the band is near white
    shaded = (band[..., 2] > 240) & (band[..., 0] < 215) & (band[..., 0] > 195)
    assert shaded.sum() > 500

import numpy as np
import pytest
from replay_fakes import assert_not_blank, is_blue, make_trial, read_png

from panovln_cli.errors import DataError
from panovln_cli.replay.trial import plane_axes, render_trial
from panovln_cli.trial_log import parse_trial


def test_trial_figure_and_timeline(tmp_path):
    t = make_trial(tmp_path / "t.jsonl")
    res = render_trial(tmp_path / "t.png", t)
    img = read_png(res["path"])
    assert_not_blank(img)
    assert res["path"].stat().st_size > 10_000
    m = res["metrics"]
    assert m.Calls == 5 and m.Pauses == 1 and res["pauses"] == 1
    tl = res["timeline"]
    assert len(tl.calls) == 5 and all(c[2] is not None for c in tl.calls)
    assert len(tl.motions) == 5 and len(tl.poses) == 25
    # motion bars and the odometry path are blue; the pause bar red
    assert sum(is_blue(p) for p in img.reshape(-1, 3)[::7]) > 500
    red = (img[..., 0] > 190) & (img[..., 1] < 70) & (img[..., 2] < 70)
    assert red.sum() > 300


def test_plane_axes():
    yup = np.array([[0, 0, 0], [1, 0.01, 2], [2, 0, 4.0]])
    assert plane_axes(yup) == (0, 2, "y")
    assert plane_axes(yup[:, [0, 2, 1]]) == (0, 1, "z")
    assert plane_axes(yup, "z-up") == (0, 1, "z")


def test_z_up_trial_and_errors(tmp_path):
    t = make_trial(tmp_path / "z.jsonl", yup=False)
    assert render_trial(tmp_path / "z.png", t)["path"].is_file()
    with pytest.raises(DataError, match="not found"):
        render_trial(tmp_path / "x.png", tmp_path / "none.jsonl")
    (tmp_path / "bad.jsonl").write_text('{"t": 1, "event": "request"}\n')
    with pytest.raises(DataError, match="start"):
        render_trial(tmp_path / "x.png", tmp_path / "bad.jsonl")
    with pytest.raises(DataError, match="start"):
        parse_trial([{"t": 0, "event": "pose", "position": [0, 0, 0]}])


def test_trial_with_observation_frames(tmp_path):
    t = make_trial(tmp_path / "t.jsonl", frames=True)
    res = render_trial(tmp_path / "t.png", t, markers=3)
    assert res["frames"] == 3
    img = read_png(res["path"])
    # the strip of observations fills the bottom of the figure with colourful pixels
    bottom = img[int(0.8 * img.shape[0]) :]
    sat = bottom.max(axis=2).astype(int) - bottom.min(axis=2)
    assert (sat > 60).mean() > 0.2
    (tmp_path / "frames" / "call0.png").unlink()
    with pytest.raises(DataError, match="frame of call 0"):
        render_trial(tmp_path / "t.png", t, markers=5)

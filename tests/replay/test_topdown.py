import numpy as np
from replay_fakes import FakeSim, assert_not_blank, colour_near, is_blue, is_green, make_record, read_png

from panovln_cli.replay import style
from panovln_cli.replay.topdown import MapRaster, choose_view, render_topdown
from panovln_cli.rundir import parse_record


def _setup():
    rec = parse_record(make_record(), "t")
    return rec, FakeSim().topdown_map()


def test_topdown_png_has_blue_executed_and_green_reference(tmp_path):
    rec, tdmap = _setup()
    marks = [(1, rec.positions[0]), (2, rec.positions[-1])]
    res = render_topdown(
        tmp_path / "map.png",
        tdmap,
        rec.positions,
        rec.reference_locations,
        goal=rec.goal_position,
        markers=marks,
    )
    path = res["path"]
    assert path.stat().st_size > 10_000
    img = read_png(path)
    assert_not_blank(img)
    # midpoints of executed segments (away from the markers) are blue
    mids = 0.5 * (rec.positions[3:12] + rec.positions[4:13])
    for col, row in res["to_px"](mids):
        assert colour_near(img, col, row, is_blue), (col, row, img[int(row), int(col)])
    # the reference runs 0.35 m beside it: green there
    ref_mid = 0.5 * (rec.reference_locations[:2] + rec.reference_locations[1:3])
    for col, row in res["to_px"](ref_mid):
        assert colour_near(img, col, row, is_green), (col, row)
    # outside both paths: the walkable area colour, not blue/green
    col, row = res["to_px"](np.array([[2.0, 0.0, 2.0]]))[0]
    assert tuple(img[int(row), int(col)]) == style.WALKABLE_RGB


def test_view_contains_paths_and_success_circle():
    rec, tdmap = _setup()
    v = choose_view(tdmap, [rec.positions], rec.goal_position, 3.0)
    g = rec.goal_position
    assert v.x0 <= g[0] - 3 and v.x1 >= g[0] + 3 and v.z0 <= g[2] - 3
    assert v.x0 <= rec.positions[:, 0].min() and v.z1 >= rec.positions[:, 2].max()


def test_map_raster_draws_progressively():
    rec, tdmap = _setup()
    r = MapRaster(tdmap, rec.positions, rec.reference_locations, goal=rec.goal_position, max_size=200)
    assert max(r.static.shape[:2]) <= 201
    early, late = r.frame(1, 0.0), r.frame(len(rec.positions) - 1, 0.0)

    def blue(im):
        return sum(is_blue(p) for p in im.reshape(-1, 3)[::3])

    assert blue(late) > blue(early) > 0
    col, row = r._px(rec.reference_locations[1:2])[0]
    assert colour_near(r.static, col, row, is_green)

from replay_fakes import FakeSim, assert_not_blank, colour_near, is_blue, make_record, read_png

from panovln_cli.replay.strip import metrics_line, render_case, render_strip
from panovln_cli.rundir import parse_record


def _panos(n=4):
    sim = FakeSim()
    from panovln_cli.sim.base import AgentState

    return [sim.render_erp(64, state=AgentState.from_heading([1 + i, 0, 4], 0.5 * i)).rgb for i in range(n)]


def test_strip_png(tmp_path):
    rec = parse_record(make_record(), "t")
    p = render_strip(
        tmp_path / "s.png",
        _panos(),
        [1, 2, 3, 4],
        rec.instruction,
        rec.metrics,
        captions=["a", "b", "c", "d"],
        title="t",
    )
    img = read_png(p)
    assert img.shape[1] > 3 * img.shape[0]  # a wide strip of four 2:1 panoramas
    assert_not_blank(img)
    # the panoramas' colourful pixels fill a large part of the figure
    sat = img.max(axis=2).astype(int) - img.min(axis=2)
    assert (sat > 60).mean() > 0.3


def test_case_png_map_and_panoramas(tmp_path):
    rec = parse_record(make_record(), "t")
    marks = [(k + 1, rec.positions[i]) for k, i in enumerate([0, 12, 30, 42])]
    res = render_case(
        tmp_path / "c.png",
        FakeSim().topdown_map(),
        rec.positions,
        rec.reference_locations,
        rec.goal_position,
        3.0,
        marks,
        _panos(),
        rec.instruction,
        rec.metrics,
    )
    img = read_png(res["path"])
    assert_not_blank(img)
    mids = 0.5 * (rec.positions[4:10] + rec.positions[5:11])
    assert all(colour_near(img, c, r, is_blue) for c, r in res["to_px"](mids))


def test_metrics_line_formats_inf():
    s = metrics_line({"ne": float("inf"), "success": 0.0, "spl": 0.0, "steps": 12})
    assert "NE inf" in s and "SR 0" in s and "steps 12" in s

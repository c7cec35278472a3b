"""The HTML report in a real headless Chromium (Debian's ``chromium``): loads without console
errors, a header click sorts the table, the filter hides rows, an episode page shows its images."""

from __future__ import annotations

import pytest
from cdp import Browser, find_chromium
from replay_fakes import make_record, make_run

from panovln_cli.replay.report import build_report

CHROMIUM = find_chromium()
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(CHROMIUM is None, reason="no chromium (apt-get install chromium)"),
]

COLUMN = "Array.from(document.querySelectorAll('#episodes thead th')).findIndex(t => t.textContent.trim() === '{}')"
VALUES = "Array.from(document.querySelectorAll('#episodes tbody tr')).filter(r => !r.hidden).map(r => r.cells[{}].textContent.trim())"


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from replay_fakes import FakeSim

    from panovln_cli.sim import base

    old = base.BACKENDS._entries.get("mesh")
    base.register_backend("mesh", FakeSim)
    try:
        recs = []
        for k, n in enumerate((40, 12, 25, 31)):
            r = make_record(str(k + 3), actions=[1] * (n - 1) + [0], seed=k)
            r["ne"] = [2.5, 6.0, 0.7, 4.4][k]
            r["success"] = float(r["ne"] < 3.0)
            recs.append(r)
        recs[1]["instruction"] = "turn <left> & stop"
        run = make_run(tmp_path_factory.mktemp("b") / "run", recs, overrides=["replay.erp_height=48", "replay.dpi=60"])
        res = build_report(run, episodes="all")
    finally:
        base.BACKENDS._entries["mesh"] = old
    return res["index"]


def test_index_loads_sorts_and_filters(report):
    with Browser(CHROMIUM) as b:
        b.open(report.as_uri())
        assert b.eval("document.querySelectorAll('#episodes tbody tr').length") == 4
        assert b.eval("Array.from(document.images).every(i => i.complete && i.naturalWidth > 0)")
        ne = b.eval(COLUMN.format("NE"))
        assert b.eval(VALUES.format(ne)) == ["2.50", "6.00", "0.70", "4.40"]  # record order
        b.eval(f"document.querySelectorAll('#episodes thead th')[{ne}].click()")
        assert b.eval(VALUES.format(ne)) == ["0.70", "2.50", "4.40", "6.00"]
        b.eval(f"document.querySelectorAll('#episodes thead th')[{ne}].click()")
        assert b.eval(VALUES.format(ne)) == ["6.00", "4.40", "2.50", "0.70"]
        steps = b.eval(COLUMN.format("steps"))
        b.eval(f"document.querySelectorAll('#episodes thead th')[{steps}].click()")
        assert b.eval(VALUES.format(steps)) == ["12", "25", "31", "40"]  # numeric, not text order
        b.eval("const f = document.getElementById('failures'); f.checked = true; f.dispatchEvent(new Event('change'))")
        assert sorted(b.eval(VALUES.format(ne))) == ["4.40", "6.00"]
        assert b.eval("document.getElementById('shown').textContent") == "2 of 4 episodes shown"
        b.eval("document.getElementById('failures').click()")
        b.eval("const q = document.getElementById('filter'); q.value = '3'; q.dispatchEvent(new Event('input'))")
        assert "3" in b.eval(VALUES.format(1))
        assert b.errors == []


def test_episode_page_shows_images(report):
    with Browser(CHROMIUM) as b:
        b.open(report.as_uri())
        href = b.eval("document.querySelector('#episodes tbody tr a').href")
        b.open(href)
        imgs = b.eval("Array.from(document.images).map(i => [i.id, i.complete && i.naturalWidth > 0])")
        assert imgs == [["topdown", True], ["strip", True]]
        assert b.eval("document.querySelectorAll('#plans tbody tr').length") > 0
        b.eval("document.querySelector('a[href=\"../../index.html\"]').click()")
        b.wait_event("Page.loadEventFired")
        assert b.eval("location.href") == report.as_uri()
        b.open(report.parent.joinpath("ep", "4", "index.html").as_uri())
        assert b.eval("document.getElementById('instruction').textContent") == "turn <left> & stop"
        assert b.errors == []

"""``replay.report``: the offline HTML report (page structure, links, escaping, bounds, atomicity)."""

from __future__ import annotations

import os
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote

import pytest
from replay_fakes import make_record, make_run

from panovln_cli.errors import ConfigError, DataError
from panovln_cli.replay import report as report_mod
from panovln_cli.replay.report import build_report, parse_episode_bound

EVIL = "go <script>alert(1)</script> & \"stop\" 'here'"


class Page(HTMLParser):
    """Collects tags with attributes, text per element id, table rows and script/style/link tags."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict]] = []
        self.ids: dict[str, str] = {}
        self._open: list[tuple[str, str | None]] = []
        self.rows: dict[str, list[list[str]]] = {}
        self._table: list[str | None] = []
        self._row: list[str] | None = None
        self._cell: list[str] | None = None
        self.scripts = 0
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        if tag == "script":
            self.scripts += 1
        if a.get("id"):
            self.ids[a["id"]] = ""
        if tag in ("img", "input", "meta", "link", "br"):
            return
        self._open.append((tag, a.get("id")))
        if tag == "table":
            self._table.append(a.get("id"))
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None and self._row is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            tid = self._table[-1] if self._table else None
            self.rows.setdefault(tid or "", []).append(self._row)
            self._row = None
        elif tag == "table" and self._table:
            self._table.pop()
        while self._open:
            t, _ = self._open.pop()
            if t == tag:
                break

    def handle_data(self, data):
        for _, i in self._open:
            if i:
                self.ids[i] += data
        if self._cell is not None:
            self._cell.append(data)

    def attrs(self, tag: str, key: str) -> list[str]:
        return [a[key] for t, a in self.tags if t == tag and key in a]


def _records():
    a = make_record("7")
    b = make_record("12", actions=[1] * 10 + [3] * 2, seed=1)
    b.update(success=0.0, stop_called=False, spl=0.0, collisions=3, ne=4.2)
    c = make_record("<b>&x", seed=2)
    c["instruction"] = EVIL
    return [a, b, c]


@pytest.fixture
def run(tmp_path):
    return make_run(
        tmp_path / "run",
        _records(),
        overrides=["replay.erp_height=32", "replay.dpi=50"],
        summary={"run": "x", "episodes": 3, "invalid": 0, "NE": 1.7, "SR": 66.7, "SPL": 60.0},
    )


@pytest.fixture
def built(run, fake_backend):
    calls = []
    res = build_report(run, episodes="all", progress=lambda d, t, i: calls.append((d, t, i)))
    return run, res, calls


def test_index_has_summary_table_links_and_config(built):
    run, res, calls = built
    assert res["index"] == run / "report" / "index.html" and res["rendered"] == 3 == res["episodes"]
    assert [c[:2] for c in calls] == [(1, 3), (2, 3), (3, 3)]
    text = res["index"].read_text()
    p = Page(text)
    head = p.rows["episodes"][0]
    assert head == ["map", "episode", "scene", "SR", "NE", "SPL", "nDTW", "steps", "calls", "collisions", "stop called"]
    body = {r[1]: r for r in p.rows["episodes"][1:]}
    assert set(body) == {"7", "12", "<b>&x"}
    assert body["12"][3] == "0" and body["12"][4] == "4.20" and body["12"][9] == "3" and body["12"][10] == "no"
    assert body["7"][3] == "1" and body["7"][10] == "yes" and body["7"][9] == "—"
    summary = p.rows["summary"]
    assert summary[0][:3] == ["episodes", "invalid", "NE"] and summary[1][0] == "3" and summary[1][2] == "1.70"
    assert "policy:" in p.ids["config"] and "bench:" in p.ids["config"]
    assert {"filter", "failures", "episodes"} <= set(p.ids)
    # every link and image resolves inside the report folder
    for ref in p.attrs("a", "href") + p.attrs("img", "src"):
        assert not ref.startswith(("http:", "https:", "//", "/")), ref
        assert (res["index"].parent / unquote(ref)).is_file(), ref
    assert len(p.attrs("img", "src")) == 3
    assert p.scripts == 1 and not p.attrs("script", "src") and not p.attrs("link", "href")  # inline only


def test_text_is_escaped(built):
    run, res, _ = built
    text = res["index"].read_text()
    assert "<b>&x" not in text and "&lt;b&gt;&amp;x" in text
    page = next(p for p in (run / "report" / "ep").glob("*/index.html") if "alert" in p.read_text())
    ptext = page.read_text()
    assert "<script>alert" not in ptext and "&lt;script&gt;alert(1)&lt;/script&gt;" in ptext
    assert Page(ptext).ids["instruction"] == EVIL  # round-trips to the original text


def test_episode_page_has_map_strip_plans(built):
    run, _, _ = built
    rec = _records()[1]
    page = run / "report" / "ep" / "12" / "index.html"
    p = Page(page.read_text())
    assert p.attrs("img", "src") == ["topdown.png", "strip.png"]
    for src in p.attrs("img", "src"):
        assert (page.parent / src).stat().st_size > 1000
    plans = p.rows["plans"]
    assert plans[0][:3] == ["call", "step", "E"] and len(plans) == 1 + len(rec["plans"])
    first = rec["plans"][0]
    assert plans[1][:3] == ["0", str(first["step"]), str(first["executed"])]
    assert plans[1][4].split() == [f"{u:.2f}" for u in first["uncertainty"]]
    assert "video" not in p.ids
    hrefs = p.attrs("a", "href")
    assert "../../index.html" in hrefs and "../7/index.html" in hrefs  # back + previous in record order


def test_existing_replay_video_is_linked(run, fake_backend, tmp_path):
    vid = run / "replay" / "7" / "video.mp4"
    vid.parent.mkdir(parents=True)
    vid.write_bytes(b"\0" * 100)
    build_report(run, episodes=1)
    p = Page((run / "report" / "ep" / "7" / "index.html").read_text())
    src = p.attrs("video", "src")
    assert src == ["../../../replay/7/video.mp4"]
    assert (run / "report" / "ep" / "7" / src[0]).resolve() == vid.resolve()


def test_video_rendered_with_video_flag(run, fake_backend):
    build_report(run, episodes=1, video=True, replay_cfg=_small_cfg(video_erp_height=32))
    d = run / "report" / "ep" / "7"
    assert Page((d / "index.html").read_text()).attrs("video", "src") == ["video.mp4"]
    assert (d / "video.mp4").stat().st_size > 1000


def _small_cfg(**kw):
    from panovln_cli.config.sections.replay import ReplayConfig

    return ReplayConfig(erp_height=32, dpi=50, **kw)


def test_bounds_select_episodes(run, fake_backend):
    res = build_report(run, episodes="failures")
    assert res["rendered"] == 1 and res["episodes"] == 3
    p = Page(res["index"].read_text())
    rendered = [r[1] for r in p.rows["episodes"][1:] if r[0] != "not rendered"]
    assert rendered == ["12"] and not (run / "report" / "ep" / "7").exists()
    assert build_report(run, episodes=2)["rendered"] == 2
    assert parse_episode_bound(None) == 20 and parse_episode_bound("ALL") == "all"
    for bad in ("0", "-3", "some", ""):
        with pytest.raises(ConfigError, match="--episodes") as e:
            parse_episode_bound(bad)
        assert "failures" in e.value.fix


def test_summary_recomputed_without_summary_json(tmp_path, fake_backend):
    run = make_run(tmp_path / "run", _records()[:2], overrides=["replay.erp_height=32", "replay.dpi=50"])
    res = build_report(run, episodes=1)
    p = Page(res["index"].read_text())
    assert "recomputed" in res["index"].read_text()
    row = dict(zip(p.rows["summary"][0], p.rows["summary"][1]))
    assert row["episodes"] == "2" and row["SR"] == "50.00"


def test_not_a_run_directory(tmp_path):
    with pytest.raises(DataError, match="run directory not found"):
        build_report(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataError, match="meta.json") as e:
        build_report(tmp_path / "empty")
    assert e.value.where == str(tmp_path / "empty" / "meta.json")


def test_interrupted_build_keeps_previous_report(run, fake_backend, monkeypatch):
    build_report(run, episodes=1)
    before = (run / "report" / "index.html").read_text()

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(report_mod, "_write_index", boom)
    with pytest.raises(KeyboardInterrupt):
        build_report(run, episodes="all")
    assert (run / "report" / "index.html").read_text() == before
    assert [p.name for p in run.iterdir() if p.name.startswith(".report")] == []  # temp folder removed
    mode = os.stat(run / "report").st_mode & 0o777
    assert mode & 0o700 == 0o700


def test_colliding_safe_names_get_distinct_pages(tmp_path, fake_backend):
    recs = [make_record("a b"), make_record("a_b", seed=3)]
    run = make_run(tmp_path / "run", recs, overrides=["replay.erp_height=32", "replay.dpi=50"])
    build_report(run, episodes="all")
    pages = sorted(p.parent.name for p in (run / "report" / "ep").glob("*/index.html"))
    assert pages == ["a_b", "a_b-2"]
    titles = {Page(p.read_text()).ids["instruction"] for p in (run / "report" / "ep").glob("*/index.html")}
    assert len(titles) == 1  # same instruction, two pages
    links = Page((run / "report" / "index.html").read_text()).attrs("a", "href")
    assert "ep/a_b/index.html" in links and "ep/a_b-2/index.html" in links


def test_report_to_custom_out(run, fake_backend, tmp_path):
    out = tmp_path / "site" / "r"
    res = build_report(run, out, episodes=1)
    assert res["index"] == out / "index.html" and res["index"].is_file()
    assert not (run / "report").exists()
    assert isinstance(res["out"], Path)

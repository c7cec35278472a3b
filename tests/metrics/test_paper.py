"""The paper's tables as data (configs/paper/*.yaml): values against the paper's text, validation.

The paper (``PanoVLN.tex``) lives outside the repository (``../shared/paper/`` beside a checkout, or
``$PANOVLN_PAPER_TEX``): when it is there every cell of every table is checked against it, and every
quoted statement is found in it; hard-coded values keep a clean clone's tests meaningful.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from panovln_cli.errors import ConfigError
from panovln_cli.metrics.paper import load_file, load_table, load_tables, table_ids

ROOT = Path(__file__).resolve().parents[2]
TEX = Path(os.environ.get("PANOVLN_PAPER_TEX", ROOT.parent / "shared" / "paper" / "PanoVLN.tex"))
IDS = {"main", "cge-ablation", "geometry-encoder", "sampling", "horizon", "data-scale", "data-composition",
       "backbone", "realworld-efficiency", "realworld-navigation", "action-uncertainty", "path-turns"}


@pytest.fixture(scope="module")
def tables():
    return load_tables()


def value(t, row, key):
    return t.cells(t.find_row(row))[key]


def test_every_results_table_and_figure_has_a_file(tables):
    assert set(tables) == IDS
    assert {t.source for t in tables.values() if t.kind == "table"} == {
        "tab:simulation_main", "tab:cge_ablation", "tab:spatial_encoder_ablation", "tab:sampling_ablation",
        "tab:data_ablation", "tab:backbone_ablation", "tab:realworld_efficiency"}
    for t in tables.values():
        if t.kind == "figure":  # the paper prints no values of its figures: none invented
            assert not t.numbers_printed and t.statements
            assert all(r.same_as for r in t.rows), t.id


@pytest.mark.parametrize("table, row, key, expected", [
    ("main", "panovln", "r2r_SR", 77.3), ("main", "panovln", "rxr_nDTW", 73.3),
    ("main", "correctnav-restricted", "rxr_nDTW", 75.2), ("main", "PanoVLN† (Ours)", "r2r_OS", 79.7),
    ("main", "gridmm", "rxr_SR", None), ("main", "law", "rxr_NE", 10.90), ("main", "cma", "depth", True),
    ("main", "cma", "pano", False), ("main", "aux-think-restricted", "rxr_nDTW", None),
    ("cge-ablation", "Fixed: 6 actions", "r2r_SPL", 58.7), ("cge-ablation", "random", "rxr_nDTW", 64.9),
    ("geometry-encoder", "unik3d", "rxr_NE", 3.92), ("sampling", "random", "OS", 70.7),
    ("sampling", "decision", "SR", 62.8), ("data-composition", "vlnce-dagger", "r2r_NE", 3.10),
    ("data-composition", "vlnce", "dagger", False), ("backbone", "qwen2.5-vl-7b", "rxr_SR", 76.3),
    ("realworld-efficiency", "janusvln", "Calls", 101.7), ("realworld-efficiency", "panovln", "Latency", 1.08),
    ("horizon", "erp-h18", "H", 18),
])
def test_values_as_printed(tables, table, row, key, expected):
    assert value(tables[table], row, key) == expected


def test_units_and_directions(tables):
    cols = {c.key: c for c in tables["main"].columns}
    assert (cols["r2r_NE"].unit, cols["r2r_NE"].better, cols["r2r_NE"].bench) == ("m", "lower", "r2r")
    assert (cols["rxr_nDTW"].unit, cols["rxr_nDTW"].better, cols["rxr_nDTW"].group) == ("%", "higher",
                                                                                        "RxR Val-Unseen")
    rw = {c.key: c for c in tables["realworld-efficiency"].columns}
    assert [rw[k].unit for k in ("Time", "Speed", "Wait", "Pauses", "Calls", "Latency")] == [
        "s", "cm/s", "%", "count", "count", "s"]
    assert rw["Speed"].better == "higher" and rw["Pauses"].better == "lower"


def test_numbers_the_text_states_follow_from_the_rows(tables):
    main = tables["main"]
    others = [r for r in main.rows if not r.ours]
    for key, margin in (("r2r_SR", 11.9), ("rxr_SR", 8.7)):  # "exceeding the previous best … by 11.9 and 8.7"
        best = max(main.cells(r)[key] for r in others if main.cells(r)[key] is not None)
        assert value(main, "panovln", key) - best == pytest.approx(margin)
    assert [s.value for s in main.stated] == [11.9, 8.7]
    dc = tables["data-composition"]
    gains = [value(dc, b, k) - value(dc, a, k) for a, b in (("vlnce", "vlnce-dagger"),
                                                            ("vlnce-dagger", "vlnce-dagger-panovln"))
             for k in ("r2r_SR", "rxr_SR", "r2r_SPL", "rxr_SPL")]
    # the text: DAgger +5.3/+7.0 SR, +4.2/+6.7 SPL; our data +3.4/+3.9 SR, +2.7/+2.0 SPL
    assert gains == pytest.approx([5.3, 7.0, 4.2, 6.7, 3.4, 3.9, 2.7, 2.0])
    assert sorted(s.value for s in dc.stated) == sorted([5.3, 7.0, 4.2, 6.7, 3.4, 3.9, 2.7, 2.0])
    assert (value(dc, "vlnce-dagger", "rxr_nDTW"), value(dc, "vlnce-dagger-panovln", "rxr_nDTW")) == (71.4, 73.3)
    bb = tables["backbone"]  # "Replacing it with Qwen3.5-4B improves SR by 1.1 and 2.3 points"
    assert [value(bb, "qwen3.5-4b", k) - value(bb, "qwen3-vl-4b", k) for k in ("r2r_SR", "rxr_SR")] == pytest.approx(
        [1.1, 2.3])


def test_rows_marked_same_as_hold_the_same_values(tables):
    checked = 0
    for t in tables.values():
        for r in t.rows:
            if not r.same_as:
                continue
            other_id, other_row = r.same_as.split("/")
            o = tables[other_id]
            mine = {(c.bench, c.metric): v for c, v in zip(t.columns, r.values) if c.metric}
            theirs = {(c.bench, c.metric): v for c, v in zip(o.columns, o.find_row(other_row).values) if c.metric}
            shared = mine.keys() & theirs.keys()
            assert shared and all(mine[k] == theirs[k] for k in shared), f"{t.id}/{r.id} vs {r.same_as}"
            checked += 1
    assert checked >= 7


# ---- against the paper's LaTeX source, when it is there --------------------------------------

def _tex() -> str:
    if not TEX.is_file():
        pytest.skip(f"the paper is not at {TEX} (set PANOVLN_PAPER_TEX)")
    return TEX.read_text(encoding="utf-8")


def _tex_rows(tex: str, label: str) -> list[list[str]]:
    """Cells of the rows between \\midrule and \\bottomrule of the tabular after ``\\label{label}``."""
    start = tex.index("\\midrule", tex.index("\\begin{tabular}", tex.index(f"\\label{{{label}}}")))
    body = re.sub(r"\\rowcolor\{[^}]*\}|\\midrule", "", tex[start:tex.index("\\bottomrule", start)])
    return [[c.strip() for c in r.split("&")] for r in body.split("\\\\") if r.strip()]


def _cell(c: str):
    c = re.sub(r"\\textbf\{([^}]*)\}", r"\1", c).strip()
    if c == "--":
        return None
    if c in ("\\checkmark", "$\\checkmark$"):
        return True
    return False if c == "" else float(c)


def test_every_cell_matches_the_paper(tables):
    tex = _tex()
    for t in tables.values():
        if t.kind != "table":
            continue
        rows = _tex_rows(tex, t.source)
        assert len(rows) == len(t.rows), t.id
        for r, cells in zip(t.rows, rows):
            label = cells.pop(0) if len(cells) == len(t.columns) + 1 else None
            want = [False if v is None and c.unit == "flag" else v for c, v in zip(t.columns, r.values)]
            assert [_cell(c) for c in cells] == want, f"{t.id}/{r.id}"
            if r.cite:
                assert f"\\cite{{{r.cite}}}" in label, f"{t.id}/{r.id}"


def test_statements_are_quoted_verbatim(tables):
    tex = re.sub(r"\s+", " ", _tex())
    for t in tables.values():
        assert f"\\label{{{t.source}}}" in tex
        for s in [*t.statements, *(x.quote for x in t.stated)]:
            assert re.sub(r"\s+", " ", s) in tex, f"{t.id}: {s}"


# ---- validation ------------------------------------------------------------------------------

GOOD = """id: tiny
source: tab:tiny
kind: table
title: Tiny
caption: A tiny table.
columns:
  - {key: SR, label: SR, metric: SR, unit: "%", better: higher}
  - {key: pano, label: Pano., unit: flag}
rows:
  - {id: a, label: A, values: [50.0, true]}
"""


def _write(tmp_path: Path, text: str, name: str = "tiny") -> Path:
    p = tmp_path / f"{name}.yaml"
    p.write_text(text)
    return p


def test_a_good_file_loads(tmp_path):
    t = load_file(_write(tmp_path, GOOD))
    assert t.find_row("a").values == [50.0, True] and t.find_row(" a ".strip()).label == "A"
    assert table_ids(tmp_path) == ["tiny"] and load_table("tiny", tmp_path).id == "tiny"


@pytest.mark.parametrize("edit, field", [
    (("[50.0, true]", "[50.0]"), "rows[0] (a).values: 1 value(s) for 2 columns"),
    (("[50.0, true]", "['--', true]"), "rows[0] (a).values[0] (column SR): expected a number"),
    (("[50.0, true]", "[50.0, 1]"), "rows[0] (a).values[1] (column pano): expected true/false"),
    (("metric: SR,", "metric: Success,"), "metric 'Success' is not one of"),
    (("unit: \"%\"", "unit: percent"), "columns[0].unit"),
    (("caption: A tiny table.", "caption: A tiny table.\ncolour: red"), "colour: Extra inputs are not permitted"),
    (("title: Tiny\n", ""), "title: Field required"),
    (("{id: a, label: A,", "{label: A,"), "rows[0].id: Field required"),
])
def test_bad_files_name_the_file_and_field(tmp_path, edit, field):
    p = _write(tmp_path, GOOD.replace(*edit))
    with pytest.raises(ConfigError) as e:
        load_file(p)
    assert e.value.exit_code == 2 and e.value.where == str(p) and field in str(e.value)


def test_id_must_be_the_file_name_and_unknown_ids_list_the_known(tmp_path):
    with pytest.raises(ConfigError, match="differs from the file name"):
        load_file(_write(tmp_path, GOOD, name="other"))
    with pytest.raises(ConfigError) as e:
        load_table("mian")
    assert e.value.exit_code == 2 and "no paper table 'mian'" in str(e.value)
    assert "cge-ablation" in e.value.fix and "main" in e.value.fix


def test_unknown_row_lists_the_rows():
    with pytest.raises(ConfigError) as e:
        load_table("cge-ablation").find_row("fixed-3")
    assert "has no row 'fixed-3'" in str(e.value) and "fixed-6 (Fixed: 6 actions)" in e.value.fix


def test_paper_files_are_not_presets():
    from panovln_cli.config import list_presets
    from panovln_cli.config.loader import resolve_preset_path

    assert not [p.name for p in list_presets() if p.name.startswith("paper/")]
    with pytest.raises(ConfigError, match="no preset or file named 'horizon'"):
        resolve_preset_path("horizon")  # configs/paper/horizon.yaml is data, not a preset

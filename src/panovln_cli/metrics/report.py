"""What ``panovln metrics RUN…`` prints for eval runs, in every format.

Blocks, in order: the metrics table (paper column order, :func:`~.tables.run_grid`) or, with
``--compare``, the runs next to the paper's rows (:mod:`.compare`); the 95% bootstrap interval of
OS/SR/SPL/nDTW/SDTW of each run; the paired differences A − B (:mod:`.intervals`).

* ``table``/``md``: one table per block, intervals in the cell (``26.7 [16.7, 40.0]``); every block
  after the first has a title line (md: ``**title**``).
* ``csv``/``latex``: intervals as separate ``<metric>_lo``/``<metric>_hi`` columns; blocks separated
  by a blank line (latex: one tabular each, titled by a ``%`` comment).
* ``json``: DESIGN §4.5's ``{"runs": [...]}``, each run with ``"<metric>_ci": [lo, hi]`` added after
  its §4.5 keys; ``"bootstrap"`` (method, level, resamples, seed), ``"paired"`` and ``"compare"``
  added when shown. Without intervals, paired runs or a comparison it is exactly §4.5.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..fileio import dumps
from .compare import Comparison
from .intervals import INTERVAL_METRICS, Bootstrap, Interval, PairedComparison
from .tables import (
    COMPACT_EXTRAS,
    FORMATS,
    Grid,
    RunRow,
    display_rows,
    fmt,
    latex_escape,
    render_csv,
    render_latex,
    render_md,
    row_names,
    run_grid,
)


@dataclass
class EvalReport:
    rows: list[RunRow]
    boot: Bootstrap = field(default_factory=Bootstrap)
    intervals: list[dict[str, Interval | None]] | None = None  # one per row; None: not shown (--no-ci)
    paired: list[PairedComparison] = field(default_factory=list)
    comparison: Comparison | None = None

    def level(self) -> str:
        return f"{100 * self.boot.level:g}%"


def _with_ci(metric: str, v: Any, ci: Interval | None, *, signed: bool = False) -> str:
    if v is None:
        return "–"
    head = f"{v + 0.0:+.1f}" if signed else fmt(metric, v)
    return head if ci is None else f"{head} [{ci[0] + 0.0:.1f}, {ci[1] + 0.0:.1f}]"


def _split(v: Any, ci: Interval | None) -> list[Any]:
    return [v, ci[0] if ci else None, ci[1] if ci else None]


def _names(report: EvalReport, short: bool) -> tuple[str, list[str]]:
    """The runs' names as the first block shows them (a comparison: the names of its rows)."""
    if report.comparison is not None:
        shown = {ln["run"]: ln["label"] for ln in report.comparison.lines if ln["source"] == "ours"}
        return "run", [shown.get(r.run, r.run) for r in report.rows]
    return row_names(report.rows, short=short)


def interval_grid(report: EvalReport, *, text: bool, short: bool = False) -> Grid:
    """One row per run: its episodes and each metric with its interval (``text``: in one cell)."""
    header, names = _names(report, short)
    ms = INTERVAL_METRICS
    cols = ["episodes"] + (list(ms) if text else [c for m in ms for c in (m, f"{m}_lo", f"{m}_hi")])
    out = []
    for r, name, cis in zip(report.rows, names, report.intervals or []):
        vals = [getattr(r.summary, m) for m in ms]
        cells = ([_with_ci(m, v, cis[m]) for m, v in zip(ms, vals)] if text
                 else [x for m, v in zip(ms, vals) for x in _split(v, cis[m])])
        out.append([name, r.summary.episodes] + cells)
    return Grid(cols, out, None, header)


def paired_grid(report: EvalReport, *, text: bool, short: bool = False) -> Grid:
    """One row per pair: A − B of each metric with its paired interval, and the episodes paired."""
    _, names = _names(report, short)
    name = dict(zip((r.run for r in report.rows), names))
    ms = INTERVAL_METRICS
    if text:
        cols = ["shared", "dropped A", "dropped B", *ms]
        rows = [[f"{name.get(p.a, p.a)} − {name.get(p.b, p.b)}", p.episodes, p.dropped_a, p.dropped_b]
                + [_with_ci(m, p.diff[m], p.ci[m], signed=True) for m in ms] for p in report.paired]
        return Grid(cols, rows, None, "A − B")
    cols = ["B", "episodes", "dropped_a", "dropped_b"] + [c for m in ms for c in (m, f"{m}_lo", f"{m}_hi")]
    rows = [[name.get(p.a, p.a), name.get(p.b, p.b), p.episodes, p.dropped_a, p.dropped_b]
            + [x for m in ms for x in _split(p.diff[m], p.ci[m])] for p in report.paired]
    return Grid(cols, rows, None, "A")


def comparison_title(c: Comparison) -> str:
    return f"Paper: {c.table.title} ({c.table.source}) and our runs"


def comparison_block(c: Comparison, fmt_name: str) -> str:
    """The comparison alone as md (titled), csv or latex text (robot trials: after their tables)."""
    if fmt_name == "csv":
        return render_csv(c.grid())
    if fmt_name == "latex":
        return _latex(c.grid(), comparison_title(c), _better_of(c))
    return f"**{comparison_title(c)}**\n\n{render_md(c.grid())}"


def blocks(report: EvalReport, *, text: bool, short: bool = False, compact: bool = False) -> list[tuple[str, Grid]]:
    """(title, grid) of every block; ``text``: intervals inside cells; ``compact``: the terminal's
    metrics table (its few extra columns)."""
    if report.comparison is not None:
        out = [(comparison_title(report.comparison), report.comparison.grid())]
    else:
        out = [("Navigation metrics (recomputed from the records)",
                run_grid(report.rows, extras=COMPACT_EXTRAS if compact else False, short=short))]
    boot = f"{report.boot.samples} resamples, seed {report.boot.seed}"
    if report.intervals is not None:
        out.append((f"{report.level()} bootstrap intervals: value [lo, hi] (episodes resampled; {boot})",
                    interval_grid(report, text=text, short=short)))
    if report.paired:
        out.append((f"Paired differences A − B on shared episodes: value [lo, hi] ({report.level()} bootstrap; {boot})",
                    paired_grid(report, text=text, short=short)))
    return out


def _transposed(g: Grid) -> Grid:
    """Metrics as rows, runs (or pairs) as columns: five interval cells fit 80 columns side by side."""
    return Grid([r[0] for r in g.rows], [[c] + [r[j + 1] for r in g.rows] for j, c in enumerate(g.columns)],
                None, "metric")


def display(report: EvalReport) -> list[tuple[str, list[str], list[list[str]]]]:
    """(title, header, string cells) of each block for the terminal (rich tables); the interval and
    paired blocks are transposed (:func:`_transposed`)."""
    out = []
    for i, (title, g) in enumerate(blocks(report, text=True, short=True, compact=True)):
        out.append((title, *display_rows(g if i == 0 else _transposed(g))))
    return out


def _latex(grid: Grid, caption: str, better: dict[str, str]) -> str:
    def head(c: str) -> str:
        arrow = {"lower": r"$\downarrow$", "higher": r"$\uparrow$"}.get(better.get(c, ""), "")
        return latex_escape(c) + arrow
    header, cells = display_rows(grid)
    lines = [f"% {caption}", rf"\begin{{tabular}}{{@{{}}l*{{{len(grid.columns)}}}{{c}}@{{}}}}", r"\toprule",
             " & ".join([latex_escape(header[0].capitalize())] + [head(c) for c in header[1:]]) + r" \\",
             r"\midrule"]
    lines += [" & ".join(latex_escape(c) for c in r) + r" \\" for r in cells]
    return "\n".join(lines + [r"\bottomrule", r"\end{tabular}"]) + "\n"


def _better_of(c: Comparison | None) -> dict[str, str]:
    """Which way each metric of the paper table is better (its arrows)."""
    if c is None:
        return {}
    return {col.metric: col.better for col in c.table.metric_columns() if col.better and col.metric}


def report_json(report: EvalReport) -> dict[str, Any]:
    runs = []
    for i, r in enumerate(report.rows):
        entry = r.summary.to_json()
        if report.intervals is not None:
            entry.update({f"{m}_ci": (list(ci) if ci else None) for m, ci in report.intervals[i].items()})
        runs.append(entry)
    obj: dict[str, Any] = {"runs": runs}
    if report.intervals is not None or report.paired:
        obj["bootstrap"] = report.boot.to_json()
    if report.paired:
        obj["paired"] = [p.to_json() for p in report.paired]
    if report.comparison is not None:
        obj["compare"] = report.comparison.to_json()
    return obj


def render(report: EvalReport, fmt_name: str) -> str:
    if fmt_name == "json":
        return dumps(report_json(report), indent=2) + "\n"
    if fmt_name not in FORMATS:
        raise ValueError(f"unknown format {fmt_name!r}; use one of {', '.join(FORMATS)}")
    text = fmt_name in ("md", "table")
    parts = []
    for i, (title, grid) in enumerate(blocks(report, text=text)):
        if fmt_name == "csv":
            parts.append(render_csv(grid))
        elif fmt_name == "latex":
            first = i == 0 and report.comparison is None
            arrows = _better_of(report.comparison) if i == 0 else {}  # arrows on the paper's columns only
            parts.append(render_latex(grid) if first else _latex(grid, title, arrows))
        else:
            parts.append(render_md(grid) if i == 0 and report.comparison is None
                         else f"**{title}**\n\n{render_md(grid)}")
    return "\n".join(parts)


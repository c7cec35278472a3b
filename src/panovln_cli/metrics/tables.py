"""Render metric tables in the paper's column order: rich-table rows, Markdown, CSV, JSON, LaTeX.

R2R-CE columns are ``NE OS SR SPL``, RxR-CE ``NE SR SPL nDTW`` (Tables 1–2 and the execution
strategy ablation); the synthetic benchmark shows ``NE OS SR SPL nDTW``. Runs of one benchmark
are rows side by side; when runs of several benchmarks are given and their labels pair up (e.g.
the same execution strategy on R2R-CE and RxR-CE), they are laid out like the paper: one row per
label, one column group per benchmark.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..fileio import dumps
from .nav import RunSummary
from .realworld import TRIAL_KEYS, SettingResult, TrialMetrics, mean_of

BENCH_COLUMNS = {
    "r2r": ("NE", "OS", "SR", "SPL"),
    "rxr": ("NE", "SR", "SPL", "nDTW"),
}
DEFAULT_COLUMNS = ("NE", "OS", "SR", "SPL", "nDTW")
BENCH_TITLES = {"r2r": "R2R-CE", "rxr": "RxR-CE", "synthetic": "Synthetic"}
EXTRA_COLUMNS = ("SDTW", "PL", "steps", "calls", "exec/call", "episodes", "invalid")
COMPACT_EXTRAS = ("SDTW", "steps", "calls")  # the terminal table (fits 80 columns)
LOWER_IS_BETTER = {"NE", "PL", "Time", "Wait", "Pauses", "Calls", "Latency"}
FORMATS = ("table", "md", "csv", "json", "latex")


@dataclass
class RunRow:
    run: str  # the run directory as given
    bench: str  # synthetic | r2r | rxr | ... (from its config.resolved.yaml)
    label: str  # e.g. the execution strategy ("CGE (B=1.2, E_min=4)")
    summary: RunSummary


def columns_for(bench: str) -> tuple[str, ...]:
    return BENCH_COLUMNS.get(bench, DEFAULT_COLUMNS)


def value_of(s: RunSummary, col: str) -> Any:
    if col == "exec/call":
        return s.executed_per_call
    return getattr(s, col)


def fmt(col: str, v: Any) -> str:
    """Paper style: metres with 2 decimals, percentages with 1, counts as integers."""
    if v is None:
        return "–"
    if isinstance(v, str):  # a text cell (a paper row's source, a benchmark name)
        return v
    if isinstance(v, int) and not isinstance(v, bool):  # a count (episodes, a horizon)
        return str(v)
    if isinstance(v, float) and not math.isfinite(v):
        return "inf" if v > 0 else "-inf"
    if col in ("episodes", "invalid", "Calls_n"):
        return str(int(v))
    if col in ("NE", "PL", "Latency"):
        return f"{v:.2f}"
    return f"{v:.1f}"


@dataclass
class Grid:
    """A rendered table: header groups (title, span) over ``columns``, and rows of raw values."""

    columns: list[str]
    rows: list[list[Any]]
    groups: list[tuple[str, int]] | None = None
    label_header: str = "run"


def run_grid(rows: Sequence[RunRow], *, extras: bool | Sequence[str] = False, short: bool = False) -> Grid:
    """``extras``: True for every extra column, or the names to add; ``short``: run folder names."""
    benches = list(dict.fromkeys(r.bench for r in rows))
    labels = [r.label for r in rows]
    pairs = {(r.label, r.bench) for r in rows}
    grouped = len(benches) > 1 and len(pairs) == len(rows) and len(set(labels)) < len(rows)
    show_invalid = any(r.summary.invalid for r in rows)
    if grouped:
        cols, groups = [], []
        for b in benches:
            bc = list(columns_for(b)) + (["invalid"] if show_invalid and not extras else [])
            cols += [f"{BENCH_TITLES.get(b, b)} {c}" for c in bc]
            groups.append((BENCH_TITLES.get(b, b), len(bc)))
        by = {(r.label, r.bench): r.summary for r in rows}
        out = []
        for label in dict.fromkeys(labels):
            vals: list[Any] = [label]
            for b in benches:
                s = by.get((label, b))
                bc = list(columns_for(b)) + (["invalid"] if show_invalid and not extras else [])
                vals += [value_of(s, c) if s else None for c in bc]
            out.append(vals)
        return Grid(cols, out, groups, "strategy")
    if len(benches) == 1:
        base = list(columns_for(benches[0]))
    else:  # unpaired runs of several benchmarks: union of their columns in paper order
        base = [c for c in DEFAULT_COLUMNS if any(c in columns_for(b) for b in benches)]
    wanted = EXTRA_COLUMNS if extras is True else (tuple(extras) if extras else ())
    cols = base + [c for c in wanted if c not in base]
    if show_invalid and "invalid" not in cols:
        cols.append("invalid")
    header, names = row_names(rows, short=short)
    out = [[n] + [value_of(r.summary, c) for c in cols] for r, n in zip(rows, names)]
    title = BENCH_TITLES.get(benches[0], benches[0]) if len(benches) == 1 else None
    return Grid(cols, out, [(title, len(cols))] if title else None, header)


def row_names(rows: Sequence[RunRow], *, short: bool = False) -> tuple[str, list[str]]:
    """The first column of a runs table: ``("strategy", labels)`` when the runs' labels tell them
    apart, else ``("run", paths)`` (``short``: folder names, when those are unique)."""
    if len({r.label for r in rows}) == len(rows) > 1:
        return "strategy", [r.label for r in rows]
    names = [r.run for r in rows]
    if short:
        from pathlib import PurePath

        base_names = [PurePath(n).name or n for n in names]
        names = base_names if len(set(base_names)) == len(base_names) else names
    return "run", names


def _bare(col: str) -> str:
    return col.split(" ")[-1]


def render_md(grid: Grid) -> str:
    head = [grid.label_header] + grid.columns
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] + ["---:"] * len(grid.columns)) + "|"]
    for r in grid.rows:
        lines.append("| " + " | ".join([str(r[0])] + [fmt(_bare(c), v) for c, v in zip(grid.columns, r[1:])]) + " |")
    return "\n".join(lines) + "\n"


def render_csv(grid: Grid) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([grid.label_header] + grid.columns)
    for r in grid.rows:
        w.writerow([r[0]] + ["" if v is None else (round(v, 6) if isinstance(v, float) else v) for v in r[1:]])
    return buf.getvalue()


def latex_escape(s: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#"),
                 ("$", r"\$"), ("{", r"\{"), ("}", r"\}"), ("–", "--")):
        s = s.replace(a, b)
    return s


def render_latex(grid: Grid, *, caption: str | None = None) -> str:
    n = len(grid.columns)
    def arrow(c):
        return r"$\downarrow$" if _bare(c) in LOWER_IS_BETTER else r"$\uparrow$"
    lines = [rf"\begin{{tabular}}{{@{{}}l*{{{n}}}{{c}}@{{}}}}", r"\toprule"]
    if grid.groups and any(t for t, _ in grid.groups):
        head = [rf"\multirow{{2}}{{*}}{{{latex_escape(grid.label_header.capitalize())}}}"]
        rules, col = [], 2
        for title, span in grid.groups:
            head.append(rf"\multicolumn{{{span}}}{{c}}{{{latex_escape(title or '')}}}")
            rules.append(rf"\cmidrule(lr){{{col}-{col + span - 1}}}")
            col += span
        lines += [" & ".join(head) + r" \\", "".join(rules)]
        lines.append(" & ".join([""] + [f"{latex_escape(_bare(c))}{arrow(c)}" for c in grid.columns]) + r" \\")
    else:
        lines.append(" & ".join([latex_escape(grid.label_header.capitalize())]
                                + [f"{latex_escape(_bare(c))}{arrow(c)}" for c in grid.columns]) + r" \\")
    lines.append(r"\midrule")
    for r in grid.rows:
        cells = [latex_escape(str(r[0]))] + [latex_escape(fmt(_bare(c), v)) for c, v in zip(grid.columns, r[1:])]
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    if caption:
        lines.insert(0, f"% {caption}")
    return "\n".join(lines) + "\n"


def runs_json(rows: Sequence[RunRow]) -> dict[str, Any]:
    """DESIGN §4.5: ``{"runs": [one summary per run]}``."""
    return {"runs": [r.summary.to_json() for r in rows]}


def render_runs(rows: Sequence[RunRow], fmt_name: str) -> str:
    if fmt_name == "json":
        return dumps(runs_json(rows), indent=2) + "\n"
    grid = run_grid(rows)
    if fmt_name == "md":
        return render_md(grid)
    if fmt_name == "csv":
        return render_csv(grid)
    if fmt_name == "latex":
        return render_latex(grid)
    raise ValueError(f"unknown format {fmt_name!r}; use one of {', '.join(FORMATS)}")


# ---- real-world trials -------------------------------------------------------------------------

def trial_grid(trials: Sequence[TrialMetrics]) -> Grid:
    rows = [[t.trial] + [getattr(t, k) for k in TRIAL_KEYS] for t in trials]
    mean = mean_of(trials)
    rows.append(["mean"] + [mean[k] for k in TRIAL_KEYS])
    return Grid(list(TRIAL_KEYS), rows, None, "trial")


def setting_grid(settings: Sequence[SettingResult]) -> Grid:
    return Grid(["trials", "SR", "NE"], [[s.setting, s.trials, s.SR, s.NE] for s in settings], None, "setting")


TRIAL_TITLES = {"trial": "Real-world execution", "setting": "Per setting (operator)"}  # by Grid.label_header


def trial_grids(trials: Sequence[TrialMetrics], settings: Sequence[SettingResult]) -> list[Grid]:
    """The per-trial grid (and its mean row), then the per-setting grid when an operator judged any trial."""
    grids = [trial_grid(trials)]
    if any(s.SR is not None or s.NE is not None for s in settings):
        grids.append(setting_grid(settings))
    return grids


def fmt_trial(col: str, v: Any) -> str:
    """A real-world cell: ``–`` when unknown, counts as integers, else :func:`fmt`."""
    if v is None:
        return "–"
    if col in ("Pauses", "Calls", "trials") and float(v).is_integer():
        return str(int(v))
    return fmt(col, v)


def render_trials(trials: Sequence[TrialMetrics], settings: Sequence[SettingResult], fmt_name: str) -> str:
    from .realworld import realworld_json

    if fmt_name == "json":
        return dumps(realworld_json(trials), indent=2) + "\n"
    parts = []
    for g in trial_grids(trials, settings):
        if fmt_name == "csv":
            parts.append(render_csv(g))
        else:
            shown = Grid(g.columns, trial_display_rows(g)[1], g.groups, g.label_header)
            if fmt_name == "md":
                parts.append(render_md_raw(shown))
            elif fmt_name == "latex":
                parts.append(render_latex_raw(shown))
            else:
                raise ValueError(f"unknown format {fmt_name!r}; use one of {', '.join(FORMATS)}")
    return "\n".join(parts)


def render_md_raw(grid: Grid) -> str:
    """Markdown for a grid whose cells are already strings."""
    lines = ["| " + " | ".join([grid.label_header] + grid.columns) + " |",
             "|" + "|".join(["---"] + ["---:"] * len(grid.columns)) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in grid.rows]
    return "\n".join(lines) + "\n"


def render_latex_raw(grid: Grid) -> str:
    def arrow(c):
        return r"$\downarrow$" if c in LOWER_IS_BETTER else (r"$\uparrow$" if c in ("Speed", "SR") else "")
    lines = [rf"\begin{{tabular}}{{@{{}}l*{{{len(grid.columns)}}}{{c}}@{{}}}}", r"\toprule",
             " & ".join([latex_escape(grid.label_header.capitalize())]
                        + [latex_escape(c) + arrow(c) for c in grid.columns]) + r" \\",
             r"\midrule"]
    lines += [" & ".join(latex_escape(str(c)) for c in r) + r" \\" for r in grid.rows]
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def trial_display_rows(grid: Grid) -> tuple[list[str], list[list[str]]]:
    """Header and string cells of a real-world grid (:func:`trial_grid`, :func:`setting_grid`)."""
    return ([grid.label_header] + grid.columns,
            [[r[0]] + [fmt_trial(c, v) for c, v in zip(grid.columns, r[1:])] for r in grid.rows])


def display_rows(grid: Grid) -> tuple[list[str], list[list[str]]]:
    """Header and string cells for a rich table (the CLI's default ``table`` format)."""
    return ([grid.label_header] + grid.columns,
            [[str(r[0])] + [fmt(_bare(c), v) for c, v in zip(grid.columns, r[1:])] for r in grid.rows])

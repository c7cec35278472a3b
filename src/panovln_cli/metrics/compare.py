"""Our runs next to a paper table (``panovln metrics RUN… --compare TABLE``).

The comparison has the metric columns both sides have (the paper table's metrics that our rows
carry, in the paper's order) and one line per paper row and benchmark (a row of a table with R2R-CE
and RxR-CE columns gives two lines), each of our rows right under the paper row it reproduces:

* ``rows`` given (``--row``, one per run, in order): each run goes under the named row (its id or its
  label) and only the named rows are shown;
* else every paper row is shown, a run goes under the row whose label equals its own (a fixed-k
  run is labelled "Fixed: k actions", as the execution-strategy table), the others follow the table.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import ConfigError
from .paper import PaperTable, Row, norm_label
from .tables import BENCH_TITLES, Grid


@dataclass(frozen=True)
class OurRow:
    """One of our rows: a run's (or a set of trials') metrics by our metric names."""

    name: str  # shown in the table (the run's folder name)
    run: str  # the run as given (path), or what the row stands for
    bench: str | None  # synthetic | r2r | rxr | None (robot trials)
    label: str  # what it is matched on without --row (the run's strategy label)
    values: dict[str, Any] = field(default_factory=dict)


@dataclass
class Comparison:
    table: PaperTable
    metrics: list[str]
    lines: list[dict[str, Any]]  # {"source", "row", "label", "bench", <metric>: value, …}
    show_bench: bool

    def grid(self) -> Grid:
        cols = ["source"] + (["bench"] if self.show_bench else []) + self.metrics
        rows = [[ln["label"], ln["source"]] + ([ln["bench_title"]] if self.show_bench else [])
                + [ln.get(m) for m in self.metrics] for ln in self.lines]
        return Grid(cols, rows, None, self.table.label_header)

    def to_json(self) -> dict[str, Any]:
        t = self.table
        lines = [{k: v for k, v in ln.items() if k != "bench_title"} for ln in self.lines]
        return {"table": t.id, "source": t.source, "title": t.title, "columns": self.metrics, "rows": lines}


def _benches(table: PaperTable, metrics: Sequence[str]) -> list[str | None]:
    """The benchmarks of the table's metric columns, in order (``None``: a table without benchmarks)."""
    return list(dict.fromkeys(c.bench for c in table.metric_columns() if c.metric in metrics))


def _paper_lines(table: PaperTable, row: Row, metrics: Sequence[str]) -> list[dict[str, Any]]:
    cells = table.cells(row)
    out = []
    for bench in _benches(table, metrics):
        cols = [c for c in table.metric_columns() if c.bench == bench and c.metric in metrics]
        group = next((c.group for c in cols if c.group), None)
        line: dict[str, Any] = {"source": "paper", "row": row.id, "label": row.label, "bench": bench,
                                "bench_title": (group if bench else None) or "–"}
        line.update(dict.fromkeys(metrics))
        line.update({c.metric: cells[c.key] for c in cols})
        out.append(line)
    return out


def _our_line(o: OurRow, metrics: Sequence[str], row: Row | None) -> dict[str, Any]:
    line: dict[str, Any] = {"source": "ours", "row": o.name, "label": o.name, "run": o.run,
                            "paper_row": row.id if row else None, "bench": o.bench,
                            "bench_title": BENCH_TITLES.get(o.bench, o.bench) if o.bench else "–"}
    line.update({m: o.values.get(m) for m in metrics})
    return line


def _assign(table: PaperTable, ours: Sequence[OurRow], rows: Sequence[str] | None) -> list[Row | None]:
    if rows:
        if len(rows) != len(ours):
            raise ConfigError(f"{len(rows)} --row for {len(ours)} run(s)", where="--row",
                              fix="give --row once per RUN, in the order of the runs")
        return [table.find_row(r) for r in rows]
    by_label = {norm_label(r.label): r for r in table.rows}
    return [by_label.get(norm_label(o.label)) for o in ours]


def compare(table: PaperTable, ours: Sequence[OurRow], rows: Sequence[str] | None = None) -> Comparison:
    """Our rows next to ``table``'s (see the module docstring); ``rows``: ``--row`` names."""
    if not table.rows:
        from .paper import load_tables

        with_values = [i for i, t in load_tables().items() if t.rows]
        raise ConfigError(f"'{table.id}' ({table.source}) is a figure whose values the paper does not print: "
                          "there is nothing to compare", where=f"configs/paper/{table.id}.yaml",
                          fix="what the text states about it is in that file; tables with values: "
                          + ", ".join(with_values))
    have = set().union(*(o.values for o in ours)) if ours else set()
    metrics = list(dict.fromkeys(c.metric for c in table.metric_columns() if c.metric in have))
    if not metrics:
        paper = ", ".join(dict.fromkeys(c.metric for c in table.metric_columns()))
        raise ConfigError(f"our rows have none of the columns of paper table '{table.id}' ({paper})",
                          where="--compare",
                          fix="compare eval runs with a navigation table (main, cge-ablation, …) and robot trials "
                          "(--realworld) with realworld-efficiency")
    assigned = _assign(table, ours, rows)
    shown = [r for r in table.rows if not rows or any(a is r for a in assigned)]
    lines: list[dict[str, Any]] = []
    for r in shown:
        lines += _paper_lines(table, r, metrics)
        lines += [_our_line(o, metrics, r) for o, a in zip(ours, assigned) if a is r]
    lines += [_our_line(o, metrics, None) for o, a in zip(ours, assigned) if a is None]
    show_bench = any(c.bench for c in table.metric_columns()) or len({o.bench for o in ours}) > 1
    return Comparison(table, metrics, lines, show_bench)

"""The paper's results as data: ``configs/paper/<id>.yaml``, one file per results table or figure.

Each file holds the table's ``id`` (its file name), ``source`` (the LaTeX label), ``kind`` (table or
figure), title and caption, ``columns`` (``key``, the paper's ``label``, its header ``group``, and for
metric columns the ``bench`` (r2r, rxr, or none) and our ``metric`` name, the ``unit`` and which way
is ``better``) and ``rows`` exactly as printed: ``values`` follow ``columns`` in order, ``null`` is the
paper's "--", flag columns hold the check marks. A figure whose values the paper does not print has
``numbers_printed: false`` and no rows (or only rows the text identifies with a table, marked
``same_as``); ``statements`` quote the paper's text (LaTeX source, verbatim) and ``stated`` lists the
numbers it states. :func:`load_table` validates a file and names the file and field of every problem.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

from ..errors import ConfigError
from .nav import SUMMARY_KEYS
from .realworld import TRIAL_KEYS

PAPER_SUBDIR = "paper"  # under the shipped configs/
Unit = Literal["m", "%", "s", "ms", "cm/s", "count", "actions", "deg", "GB", "flag", "text"]
# our metric names a column may map to: a run's summary (DESIGN §4.5) and a trial's (§4.4)
KNOWN_METRICS = tuple(k for k in SUMMARY_KEYS if k not in ("run", "episodes", "invalid")) + tuple(TRIAL_KEYS)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Column(_Strict):
    key: str
    label: str
    group: str | None = None
    bench: str | None = None
    metric: str | None = None
    unit: Unit
    better: Literal["lower", "higher"] | None = None

    @model_validator(mode="after")
    def _metric(self) -> Column:
        if self.metric is not None and self.metric not in KNOWN_METRICS:
            raise ValueError(f"metric {self.metric!r} is not one of {', '.join(KNOWN_METRICS)}")
        return self


class Stated(_Strict):
    what: str
    value: float
    unit: str
    quote: str


class Row(_Strict):
    id: str
    label: str
    values: list[Any]
    cite: str | None = None
    block: int | None = None
    ours: bool = False
    note: str | None = None
    same_as: str | None = None  # "table/row": the same values as that row (checked by the tests)


def _check_value(col: Column, v: Any) -> str | None:
    """Why ``v`` cannot be a cell of ``col`` (``None`` when it can)."""
    if v is None:
        return None
    if col.unit == "flag":
        return None if isinstance(v, bool) else f"expected true/false (a check mark), got {v!r}"
    if col.unit == "text":
        return None if isinstance(v, str) else f"expected text, got {v!r}"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return f"expected a number in {col.unit} or null (the paper's --), got {v!r}"
    return None


class PaperTable(_Strict):
    id: str
    source: str
    kind: Literal["table", "figure"]
    title: str
    caption: str
    numbers_printed: bool = True
    label_header: str = "row"
    statements: list[str] = []
    stated: list[Stated] = []
    notes: list[str] = []
    columns: list[Column] = []
    rows: list[Row] = []

    @model_validator(mode="after")
    def _cells(self) -> PaperTable:
        problems = []
        for what, names in (("column key", [c.key for c in self.columns]), ("row id", [r.id for r in self.rows])):
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                problems.append(f"duplicate {what}(s): {', '.join(dup)}")
        for i, r in enumerate(self.rows):
            if len(r.values) != len(self.columns):
                problems.append(f"rows[{i}] ({r.id}).values: {len(r.values)} value(s) for {len(self.columns)} columns")
                continue
            for j, (c, v) in enumerate(zip(self.columns, r.values)):
                why = _check_value(c, v)
                if why:
                    problems.append(f"rows[{i}] ({r.id}).values[{j}] (column {c.key}): {why}")
        if self.kind == "table" and (not self.rows or not self.numbers_printed):
            problems.append("a table prints its numbers: it needs rows and numbers_printed: true")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    def metric_columns(self) -> list[Column]:
        return [c for c in self.columns if c.metric is not None]

    def cells(self, row: Row) -> dict[str, Any]:
        """``row``'s values by column key."""
        return dict(zip((c.key for c in self.columns), row.values))

    def find_row(self, name: str) -> Row:
        """The row whose id is ``name``, else whose label is (case and spacing ignored)."""
        for r in self.rows:
            if r.id == name:
                return r
        for r in self.rows:
            if norm_label(r.label) == norm_label(name):
                return r
        known = ", ".join(f"{r.id} ({r.label})" if r.label != r.id else r.id for r in self.rows)
        raise ConfigError(f"paper table '{self.id}' has no row '{name}'", where=f"configs/paper/{self.id}.yaml",
                          fix=f"use a row id or label: {known}")


def norm_label(s: str) -> str:
    return re.sub(r"\s+", " ", s).strip().casefold()


def paper_dir() -> Path:
    from ..config import presets_root

    return presets_root() / PAPER_SUBDIR


def table_ids(directory: Path | None = None) -> list[str]:
    d = directory or paper_dir()
    return sorted(p.stem for p in d.glob("*.yaml"))


def _loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(file)"


def load_file(path: str | Path) -> PaperTable:
    """Read and validate one paper-table file; a :class:`ConfigError` names the file and each field."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"cannot read the paper table: {exc}", where=str(path)) from exc
    if not isinstance(data, dict):
        raise ConfigError("a paper table file holds a mapping (id, source, columns, rows, …)", where=str(path))
    try:
        table = PaperTable(**data)
    except ValidationError as exc:
        lines = [f"{_loc(e['loc'])}: {e['msg'].removeprefix('Value error, ')}" for e in exc.errors()]
        raise ConfigError("invalid paper table:\n  " + "\n  ".join(lines), where=str(path),
                          fix="compare the file with the paper's table; configs/paper/README.md describes the fields"
                          ) from None
    if table.id != path.stem:
        raise ConfigError(f"id '{table.id}' differs from the file name '{path.stem}'", where=f"{path}: id",
                          fix=f"set id: {path.stem} (or rename the file)")
    return table


def load_table(table_id: str, directory: Path | None = None) -> PaperTable:
    """The paper table ``table_id`` (e.g. ``main``, ``cge-ablation``); unknown ids list the known ones."""
    d = directory or paper_dir()
    path = d / f"{table_id}.yaml"
    if not path.is_file():
        raise ConfigError(f"no paper table '{table_id}'", where=str(d),
                          fix="use one of: " + ", ".join(table_ids(d)))
    return load_file(path)


def load_tables(directory: Path | None = None) -> dict[str, PaperTable]:
    d = directory or paper_dir()
    return {i: load_file(d / f"{i}.yaml") for i in table_ids(d)}

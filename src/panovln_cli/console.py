"""Rich console, progress bars and tables — used by ``cli/`` only (the library never imports rich)."""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from typing import Any, Iterator, Sequence

from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TaskProgressColumn, TextColumn,
                           TimeElapsedColumn, TimeRemainingColumn)
from rich.table import Table

# soft_wrap: printed lines are never broken at the console width (80 columns without a terminal,
# e.g. in CI), so paths and commands a user copies stay whole; tables still fit the width
console = Console(stderr=True, soft_wrap=True)
stdout = Console(soft_wrap=True)


def plain(text: str, *, err: bool = True) -> None:
    """Print user data verbatim (paths, commands): no markup, no highlighting, never wrapped."""
    (console if err else stdout).print(str(text), markup=False, highlight=False, soft_wrap=True)


def print_error(exc: Any) -> None:
    """One clear message: what, where, how to fix (plain text: user data is never markup)."""
    kind = getattr(exc, "kind", "error")
    sys.stderr.write(f"{kind}: {exc}\n")
    sys.stderr.flush()


LOG_EVERY_S = 10.0  # without a terminal (CI, SLURM logs): one plain line at most this often
MIN_RATE_S = 0.5  # a rate (and ETA) is shown once this much time has passed


def _fmt_eta(seconds: float) -> str:
    seconds = int(max(0, seconds))
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


@contextmanager
def progress(description: str, total: int | None, *, fields: str = "") -> Iterator[Any]:
    """Progress (items done, rate, ETA). Yields ``update(advance=1, info=..., total=...)``.

    On a terminal a live rich bar; otherwise (logs of CI, SLURM, nohup) plain lines, throttled to
    one every ``LOG_EVERY_S`` seconds plus the first and the last, so logs show progress too.
    The rate (and ETA) counts the items after the first update only: a resumed run's first update
    jumps over the work done before it, which must not read as thousands of items a second.
    """
    if not console.is_terminal:
        yield from _plain_progress(description, total)
        return
    cols = [TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TaskProgressColumn(),
            TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
            TextColumn("{task.fields[info]}")]
    with Progress(*cols, console=console, transient=False) as prog:
        task = prog.add_task(description, total=total, rate="", info=fields)
        rate = _Rate()

        def update(advance: int = 1, info: str | None = None, total: int | None = None) -> None:
            t = prog.tasks[0]
            kwargs: dict[str, Any] = {"advance": advance}
            if total is not None:
                kwargs["total"] = total
            if info is not None:
                kwargs["info"] = info
            r = rate.update(t.completed + advance)
            if r > 0:
                kwargs["rate"] = f"{r:.2f}/s"
            prog.update(task, **kwargs)

        yield update


class _Rate:
    """Items per second since the first update (whose items, e.g. a resumed run's, are the baseline)."""

    def __init__(self) -> None:
        self.base: tuple[int, float] | None = None

    def update(self, done: int) -> float:
        now = time.monotonic()
        if self.base is None:
            self.base = (done, now)
            return 0.0
        el = now - self.base[1]
        # no rate from so little time (the second item may land microseconds after the first)
        return (done - self.base[0]) / el if el >= MIN_RATE_S and done > self.base[0] else 0.0


def _plain_progress(description: str, total: int | None) -> Iterator[Any]:
    state = {"done": 0, "total": total, "t0": time.monotonic(), "last": -1e9, "info": "", "rate": 0.0}
    rates = _Rate()

    def line(final: bool = False) -> None:
        el = time.monotonic() - state["t0"]
        done, tot = state["done"], state["total"]
        rate = state["rate"]
        parts = [f"{description}: {done}" + (f"/{tot}" if tot else "")]
        if tot:
            parts.append(f"{100.0 * done / tot:.0f}%")
        parts.append(f"{rate:.2f}/s" if rate > 0 else "-/s")
        parts.append(f"elapsed {_fmt_eta(el)}")
        if tot and rate > 0 and not final:
            parts.append(f"ETA {_fmt_eta((tot - done) / rate)}")
        if state["info"]:
            parts.append(state["info"])
        sys.stderr.write("  ".join(parts) + "\n")
        sys.stderr.flush()
        state["last"] = time.monotonic()

    def update(advance: int = 1, info: str | None = None, total: int | None = None) -> None:
        state["done"] += advance
        if total is not None:
            state["total"] = total
        if info is not None:
            state["info"] = info
        state["rate"] = rates.update(state["done"])
        first = state["last"] < 0
        finished = bool(state["total"]) and state["done"] >= state["total"]
        if first or finished or time.monotonic() - state["last"] >= LOG_EVERY_S:
            line(final=finished)

    yield update


IDENTITY_COLUMNS = ("run", "trial", "name", "preset")  # values a user copies: folded, never cut
IDENTITY_MIN_WIDTH = 48  # at most this much of the width is reserved for them


def table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> Table:
    t = Table(title=title, show_lines=False)
    cells = [[("" if v is None else str(v)) for v in r] for r in rows]
    for i, c in enumerate(columns):
        left = i == 0 or c in (*IDENTITY_COLUMNS, "description")
        if i == 0 or c in IDENTITY_COLUMNS:
            longest = max([len(str(c)), *(len(r[i]) for r in cells if i < len(r))])
            # no ellipsis: a long run path or preset name wraps inside its cell instead
            t.add_column(str(c), justify="left", overflow="fold", min_width=min(longest, IDENTITY_MIN_WIDTH))
        else:
            t.add_column(str(c), justify="left" if left else "right")
    for r in cells:
        t.add_row(*r)
    return t

"""Rich console, progress bars and tables — used by ``cli/`` only (the library never imports rich)."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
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


class Tracker:
    """The library's ``progress(done, total, info)`` callback shown on :func:`progress` bars.

    ``done`` is the absolute count the library reports; the tracker turns it into advances. A bar
    opens at the first call (after ``on_start``, e.g. a notice printed above it) and closes with
    :meth:`close` or the ``with`` block.

    * ``description`` set: one bar. ``phases`` > 1: the library runs that many passes that each
      count from 1 again (video frames, then Rerun frames); the bar counts on, to ``total * phases``.
    * ``description`` ``None``: one bar per phase named by the info's ``"phase: detail"`` prefix
      (``train`` without one); a phase's bar closes when ``done`` reaches its ``total``.
    * ``enabled=False`` (another rank draws the bars): calls do nothing.
    """

    def __init__(self, description: str | None = None, *, phases: int = 1, enabled: bool = True,
                 on_start: Callable[[], None] | None = None):
        self.description = description
        self.phases = max(1, int(phases))
        self.enabled = enabled
        self.on_start = on_start
        self._bars: dict[str, list[Any]] = {}  # name -> [context, update, last done]

    def __call__(self, done: int, total: int | None, info: str = "") -> None:
        if not self.enabled:
            return
        if self.description is None:
            name = info.split(":", 1)[0] if ":" in info else "train"
            self._advance(name, done, total, info.split(":", 1)[-1].strip())
            if total is not None and done >= total:
                self._close(name)
        else:
            self._advance(self.description, done, None if total is None else total * self.phases, info)

    def _advance(self, name: str, done: int, total: int | None, info: str) -> None:
        bar = self._bars.get(name)
        if bar is None:
            if self.on_start is not None:
                self.on_start()
                self.on_start = None
            ctx = progress(name, total)
            bar = self._bars[name] = [ctx, ctx.__enter__(), 0]
        _, update, last = bar
        if done < last:  # the next phase counts from 1 again
            last = 0
        update(advance=done - last, info=info, total=total)
        bar[2] = done

    def _close(self, name: str) -> None:
        bar = self._bars.pop(name, None)
        if bar is not None:
            bar[0].__exit__(None, None, None)

    def close(self) -> None:
        """End every open bar (one live display at a time: close one tracker before the next draws)."""
        for name in list(self._bars):
            self._close(name)

    def __enter__(self) -> Tracker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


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

"""``panovln metrics``: recompute and tabulate metrics from eval runs or robot trial logs."""

from __future__ import annotations

import click

from .common import config_options, load

FORMATS = ("table", "md", "csv", "json", "latex")
SUFFIX = {"table": "md", "md": "md", "csv": "csv", "json": "json", "latex": "tex"}


def _write(out: str | None, fmt: str, text: str) -> None:
    if out:
        from pathlib import Path

        from ..fileio import atomic_write_text

        atomic_write_text(Path(out) / f"metrics.{SUFFIX[fmt]}", text)


@click.command("metrics")
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option("--format", "fmt", type=click.Choice(FORMATS), default="table", show_default=True,
              help="output format (json: DESIGN §4.5)")
@click.option("--dtw", type=click.Choice(["exact", "fastdtw"]), default=None,
              help="DTW for nDTW/SDTW (default: the run's eval.dtw, exact)")
@click.option("--realworld", is_flag=True, help="PATHS are robot TRIAL.jsonl logs (DESIGN §4.4)")
@click.option("--strict", is_flag=True, help="exit 1 when recomputed metrics disagree with the run-time values")
@click.option("--behaviour", is_flag=True,
              help="also: SR/SPL with 95%% bootstrap intervals, stop rate/precision/recall, median collisions")
@config_options()
def metrics(paths, fmt, dtw, realworld, strict, behaviour, config, overrides, out) -> None:
    """Recompute NE/OS/SR/SPL/nDTW/SDTW of eval RUN directories from their records alone
    (columns in the paper's order, runs side by side), or Time/Speed/Wait/Pauses/Calls/Latency of
    robot trials with --realworld.

    --out DIR also writes the output to DIR/metrics.<md|csv|json|tex>; -c/--set eval.dtw=… and
    eval.metrics_tolerance=… set the DTW method and the tolerance of the check."""
    from rich.markup import escape

    from ..console import console, stdout, table
    from ..errors import SimulatorError
    from ..metrics import tables

    if realworld and dtw is not None:
        raise click.UsageError("--dtw applies to eval runs, not to --realworld trials")
    loaded = load(config, overrides)
    cfg = loaded.config

    if realworld:
        from ..metrics.realworld import load_trial, per_setting

        trials = [load_trial(p) for p in paths]
        for t in trials:
            for w in t.warnings:
                console.print(f"[yellow]warning:[/] {escape(f'{t.trial}: {w}')}", highlight=False, soft_wrap=True)
        settings = per_setting(trials)
        if fmt == "table":
            for g in tables.trial_grids(trials, settings):
                stdout.print(table(tables.TRIAL_TITLES[g.label_header], *tables.trial_display_rows(g)))
            text = tables.render_trials(trials, settings, "md")
        else:
            text = tables.render_trials(trials, settings, fmt)
            click.echo(text, nl=False)
        _write(out, fmt, text)
        return

    from ..metrics.recompute import dtw_choice, recompute_run

    dtw = dtw_choice(loaded, dtw)
    checks = [recompute_run(p, dtw=dtw, tolerance=cfg.eval.metrics_tolerance) for p in paths]
    disagree = 0
    for c in checks:
        for n in c.notes:
            console.print(f"note: {c.row.run}: {n}", highlight=False, markup=False, soft_wrap=True)
        if c.mismatches:
            disagree += 1
            shown = "; ".join(c.mismatches[:3])
            console.print(f"[yellow]warning:[/] {escape(c.row.run)}: {len(c.mismatches)} metric value(s) differ from "
                          f"the run-time values ({escape(shown)}{' …' if len(c.mismatches) > 3 else ''})",
                          highlight=False, soft_wrap=True)
        if c.row.summary.invalid:
            console.print(f"[yellow]{escape(c.row.run)}: {c.row.summary.invalid} episode(s) with a non-finite "
                          "distance[/]",
                          highlight=False, soft_wrap=True)
    rows = [c.row for c in checks]
    if fmt == "table":
        cols, cells = tables.display_rows(tables.run_grid(rows, extras=tables.COMPACT_EXTRAS, short=True))
        stdout.print(table("Navigation metrics (recomputed from the records)", cols, cells))
        text = tables.render_runs(rows, "md")
    else:
        text = tables.render_runs(rows, fmt)
        click.echo(text, nl=False)
    _write(out, fmt, text)
    if behaviour:
        _print_behaviour(paths, cfg.eval.success_distance_m)
    if strict and disagree:
        raise SimulatorError(f"{disagree} run(s) disagree with their run-time metrics",
                             fix="see the warnings above; the records may have been edited")


def _print_behaviour(paths, success_distance: float) -> None:
    from ..console import stdout, table
    from ..metrics.behaviour import behaviour_summary
    from ..rundir import read_records

    cols = ["run", "episodes", "SR [95% CI]", "SPL [95% CI]", "stop %", "stop prec %", "stop rec %",
            "median coll.", "steps", "exec/call"]
    rows = []
    for p in paths:
        b = behaviour_summary(list(read_records(p).values()), success_distance)
        rows.append([str(p), str(b.episodes), f"{b.SR:.1f} [{b.SR_lo:.1f}, {b.SR_hi:.1f}]",
                     f"{b.SPL:.1f} [{b.SPL_lo:.1f}, {b.SPL_hi:.1f}]", f"{b.stop_rate:.0f}", f"{b.stop_precision:.0f}",
                     f"{b.stop_recall:.0f}", "-" if b.median_collisions is None else f"{b.median_collisions:.0f}",
                     f"{b.steps:.0f}", f"{b.exec_per_call:.1f}"])
    stdout.print(table("Navigator behaviour", cols, rows))

"""``panovln metrics``: recompute and tabulate metrics from eval runs or robot trial logs."""

from __future__ import annotations

import click

from .common import config_options, load

FORMATS = ("table", "md", "csv", "json", "latex")
SUFFIX = {"table": "md", "md": "md", "csv": "csv", "json": "json", "latex": "tex"}
RESAMPLES, SEED = 2000, 0  # metrics/intervals.py: BOOTSTRAP_SAMPLES, BOOTSTRAP_SEED (a test checks)


def _write(out: str | None, fmt: str, text: str) -> None:
    if out:
        from pathlib import Path

        from ..fileio import atomic_write_text

        atomic_write_text(Path(out) / f"metrics.{SUFFIX[fmt]}", text)


@click.command("metrics")
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option("--format", "fmt", type=click.Choice(FORMATS), default="table", show_default=True,
              help="output format (json: DESIGN §4.5, plus the keys below)")
@click.option("--dtw", type=click.Choice(["exact", "fastdtw"]), default=None,
              help="DTW for nDTW/SDTW (default: the run's eval.dtw, exact)")
@click.option("--realworld", is_flag=True, help="PATHS are robot TRIAL.jsonl logs (DESIGN §4.4)")
@click.option("--strict", is_flag=True, help="exit 1 when recomputed metrics disagree with the run-time values")
@click.option("--behaviour", is_flag=True,
              help="also: SR/SPL with 95% bootstrap intervals, stop rate/precision/recall, median collisions")
@click.option("--ci/--no-ci", "ci", default=True, show_default=True,
              help="95% bootstrap intervals of each run's OS/SR/SPL/nDTW/SDTW (json: \"SR_ci\": [lo, hi], …)")
@click.option("--paired", is_flag=True,
              help="A − B of OS/SR/SPL/nDTW/SDTW on the episode ids both runs hold, with a paired 95% bootstrap "
                   "interval: the first RUN against each later one (json: \"paired\")")
@click.option("--seeds", "seed_groups", is_flag=True,
              help="PATHS are recipes NAME=RUN[,RUN…], each run one seed (or repeat) of that recipe: the mean over "
                   "its runs, each run's value, their spread and a 95% interval resampling runs and episodes; with "
                   "--paired the first recipe minus each later one (json: \"recipes\", \"recipe_paired\")")
@click.option("--same-runs", is_flag=True,
              help="with --seeds --paired: the k-th runs of the recipes share a training run (an evaluation-time "
                   "lever on the same checkpoints), so the runs are resampled jointly as the episodes are")
@click.option("--resamples", type=click.IntRange(min=1), default=RESAMPLES, show_default=True,
              help="bootstrap resamples of the episodes")
@click.option("--seed", type=click.IntRange(min=0), default=SEED, show_default=True, help="bootstrap seed")
@click.option("--compare", "compare_table", metavar="TABLE",
              help="show the runs next to the paper's table TABLE, for the columns both have: main, cge-ablation, "
                   "geometry-encoder, sampling, data-composition, backbone; realworld-efficiency with --realworld "
                   "(configs/paper/TABLE.yaml; json: \"compare\")")
@click.option("--row", "paper_rows", multiple=True, metavar="ROW",
              help="with --compare, once per RUN in order: the paper row (id or label) the RUN reproduces; only "
                   "those rows are shown")
@config_options()
def metrics(paths, fmt, dtw, realworld, strict, behaviour, ci, paired, seed_groups, same_runs, resamples, seed,
            compare_table, paper_rows, config, overrides, out) -> None:
    """Recompute NE/OS/SR/SPL/nDTW/SDTW of eval RUN directories from their records alone
    (columns in the paper's order, runs side by side), with 95% bootstrap intervals (episodes
    resampled, seeded), or Time/Speed/Wait/Pauses/Calls/Latency of robot trials with --realworld.

    --compare TABLE shows each RUN under the paper row it reproduces: the row named by its --row
    (then only the named rows are shown), else the row whose label equals the RUN's strategy label
    (e.g. 'Fixed: 6 actions'; every paper row is shown, runs without a row after them).
    --paired: the first RUN minus each later RUN on the episodes both hold.
    --seeds: PATHS are recipes NAME=RUN,RUN… (runs of one recipe from different seeds); one training run
    is one draw of its recipe, so compare recipes, not runs, where seeds disagree.

    --out DIR also writes the output to DIR/metrics.<md|csv|json|tex>; -c/--set eval.dtw=… and
    eval.metrics_tolerance=… set the DTW method and the tolerance of the check."""
    _check_flags(paths, dtw, realworld, paired, compare_table, paper_rows, seed_groups, behaviour, same_runs)
    loaded = load(config, overrides)
    cfg = loaded.config
    if realworld:
        _realworld(paths, fmt, compare_table, paper_rows, out)
        return

    from ..metrics.intervals import Bootstrap
    from ..metrics.recompute import dtw_choice

    if seed_groups:
        _recipes(paths, dtw_choice(loaded, dtw), cfg.eval.metrics_tolerance, Bootstrap(resamples, seed), paired, fmt,
                 out, same_runs)
        return
    checks = _recompute(paths, dtw_choice(loaded, dtw), cfg.eval.metrics_tolerance)
    report = _report(checks, Bootstrap(resamples, seed), ci, paired, compare_table, paper_rows)
    extra = _behaviour(paths, cfg.eval.success_distance_m, resamples, seed) if behaviour else None
    _emit(report, fmt, out, extra)
    disagree = sum(1 for c in checks if c.mismatches)
    if strict and disagree:
        from ..errors import SimulatorError

        raise SimulatorError(f"{disagree} run(s) disagree with their run-time metrics",
                             fix="see the warnings above; the records may have been edited")


def _check_flags(paths, dtw, realworld, paired, compare_table, paper_rows, seed_groups, behaviour, same_runs) -> None:
    if same_runs and not (seed_groups and paired):
        raise click.UsageError("--same-runs pairs the runs of recipes: use it with --seeds --paired")
    if seed_groups and (realworld or compare_table or behaviour):
        raise click.UsageError("--seeds summarises eval runs by recipe: use it without --realworld, --compare and "
                               "--behaviour")
    if seed_groups and paired and len(paths) < 2:
        raise click.UsageError("--seeds --paired needs two recipes or more: A=RUN,… B=RUN,… (A − B for each later)")
    if realworld and dtw is not None:
        raise click.UsageError("--dtw applies to eval runs, not to --realworld trials")
    if realworld and paired:
        raise click.UsageError("--paired compares eval runs episode by episode, not --realworld trials")
    if paired and len(paths) < 2 and not seed_groups:
        raise click.UsageError("--paired needs two runs or more: RUN_A RUN_B … (A − B for each later run)")
    if paper_rows and not compare_table:
        raise click.UsageError("--row names the paper row of a RUN: use it with --compare TABLE")


def _recompute(paths, dtw, tolerance: float) -> list:
    from rich.markup import escape

    from ..console import console
    from ..metrics.recompute import recompute_run

    checks = [recompute_run(p, dtw=dtw, tolerance=tolerance) for p in paths]
    for c in checks:
        for n in c.notes:
            console.print(f"note: {c.row.run}: {n}", highlight=False, markup=False, soft_wrap=True)
        if c.mismatches:
            shown = "; ".join(c.mismatches[:3])
            console.print(f"[yellow]warning:[/] {escape(c.row.run)}: {len(c.mismatches)} metric value(s) differ from "
                          f"the run-time values ({escape(shown)}{' …' if len(c.mismatches) > 3 else ''})",
                          highlight=False, soft_wrap=True)
        if c.row.summary.invalid:
            console.print(f"[yellow]{escape(c.row.run)}: {c.row.summary.invalid} episode(s) with a non-finite "
                          "distance[/]",
                          highlight=False, soft_wrap=True)
    return checks


def _report(checks, boot, ci: bool, paired: bool, compare_table: str | None, paper_rows):
    from ..console import plain
    from ..metrics.intervals import paired_comparison, run_intervals
    from ..metrics.report import EvalReport

    report = EvalReport([c.row for c in checks], boot,
                        [run_intervals(c.episodes, boot) for c in checks] if ci else None)
    if paired:
        a = checks[0]
        for b in checks[1:]:
            p = paired_comparison(a.row.run, a.episodes, b.row.run, b.episodes, boot)
            if p.dropped_a or p.dropped_b:
                plain(f"note: paired {p.a} − {p.b} on their {p.episodes} shared episode(s); left out: {p.dropped_a} "
                      f"of A's, {p.dropped_b} of B's")
            report.paired.append(p)
    if compare_table:
        report.comparison = _comparison(compare_table, _our_rows(checks), paper_rows)
    return report


def _recipes(specs, dtw, tolerance: float, boot, paired: bool, fmt: str, out: str | None, same_runs: bool) -> None:
    from ..metrics.recipes import parse_group, recipe_comparison, recipe_summary, render_recipes

    groups = [parse_group(s) for s in specs]
    names = [n for n, _ in groups]
    if len(set(names)) < len(names):
        raise click.UsageError(f"--seeds: a recipe name is given twice ({', '.join(names)}); name each recipe once")
    runs = {name: [(c.row.run, c.episodes) for c in _recompute(paths, dtw, tolerance)] for name, paths in groups}
    summaries = [recipe_summary(n, runs[n], boot) for n in names]
    pairs = ([recipe_comparison(names[0], runs[names[0]], n, runs[n], boot, same_runs=same_runs) for n in names[1:]]
             if paired else [])
    text = render_recipes(summaries, pairs, boot, "md" if fmt == "table" else fmt)
    click.echo(text, nl=False)
    _write(out, fmt, text)


def _our_rows(checks) -> list:
    from pathlib import PurePath

    from ..metrics.compare import OurRow

    names = [PurePath(c.row.run).name or c.row.run for c in checks]
    if len(set(names)) < len(names):
        names = [c.row.run for c in checks]
    return [OurRow(n, c.row.run, c.row.bench, c.row.label, c.row.summary.to_json()) for n, c in zip(names, checks)]


def _comparison(table_id: str, ours, paper_rows):
    from ..metrics.compare import compare
    from ..metrics.paper import load_table

    return compare(load_table(table_id), ours, list(paper_rows) or None)


def _emit(report, fmt: str, out: str | None, behaviour=None) -> None:
    """Print the report in ``fmt`` (and the ``--behaviour`` table in the same format; in json as a
    ``behaviour`` key of the one document) and write it to ``out``."""
    import json

    from rich.markup import escape

    from ..console import stdout, table
    from ..metrics.report import display, render

    if fmt == "table":
        for title, header, cells in display(report):
            stdout.print(table(escape(title), header, cells))
        text = render(report, "md")
        if behaviour:
            title, grid, _ = behaviour
            stdout.print(table(title, [grid.label_header, *grid.columns], grid.rows))
            text += _behaviour_text(behaviour, "md")
    else:
        text = render(report, fmt)
        if behaviour and fmt == "json":
            text = json.dumps({**json.loads(text), "behaviour": behaviour[2]}, indent=2) + "\n"
        elif behaviour:
            text += _behaviour_text(behaviour, fmt)
        click.echo(text, nl=False)
    _write(out, fmt, text)


def _realworld(paths, fmt: str, compare_table: str | None, paper_rows, out: str | None) -> None:
    from rich.markup import escape

    from ..console import console, stdout, table
    from ..metrics import tables
    from ..metrics.realworld import load_trial, mean_of, per_setting

    trials = [load_trial(p) for p in paths]
    for t in trials:
        for w in t.warnings:
            console.print(f"[yellow]warning:[/] {escape(f'{t.trial}: {w}')}", highlight=False, soft_wrap=True)
    settings = per_setting(trials)
    comparison = None
    if compare_table:
        from ..metrics.compare import OurRow

        ours = OurRow(f"our trials (mean of {len(trials)})", ", ".join(map(str, paths)), None, "", mean_of(trials))
        comparison = _comparison(compare_table, [ours], paper_rows)
    if fmt == "table":
        for g in tables.trial_grids(trials, settings):
            stdout.print(table(tables.TRIAL_TITLES[g.label_header], *tables.trial_display_rows(g)))
        if comparison is not None:
            from ..metrics.report import comparison_title

            stdout.print(table(comparison_title(comparison), *tables.display_rows(comparison.grid())))
    text = _trials_text(trials, settings, "md" if fmt == "table" else fmt, comparison)
    if fmt != "table":
        click.echo(text, nl=False)
    _write(out, fmt, text)


def _trials_text(trials, settings, fmt: str, comparison) -> str:
    from ..metrics import tables

    if comparison is None:
        return tables.render_trials(trials, settings, fmt)
    if fmt == "json":
        from ..fileio import dumps
        from ..metrics.realworld import realworld_json

        return dumps({**realworld_json(trials), "compare": comparison.to_json()}, indent=2) + "\n"
    from ..metrics.report import comparison_block

    return tables.render_trials(trials, settings, fmt) + "\n" + comparison_block(comparison, fmt)


def _behaviour(paths, success_distance: float, resamples: int, seed: int):
    """``--behaviour``: (title, grid of display strings, per-run dicts for json)."""
    from ..metrics import tables
    from ..metrics.behaviour import behaviour_summary
    from ..rundir import read_records

    cols = ["episodes", "SR [95% CI]", "SPL [95% CI]", "stop %", "stop prec %", "stop rec %",
            "median coll.", "steps", "exec/call"]
    rows, summaries = [], {}
    for p in paths:
        b = behaviour_summary(list(read_records(p).values()), success_distance, samples=resamples, seed=seed)
        summaries[str(p)] = b.as_dict()
        rows.append([str(p), str(b.episodes), f"{b.SR:.1f} [{b.SR_lo:.1f}, {b.SR_hi:.1f}]",
                     f"{b.SPL:.1f} [{b.SPL_lo:.1f}, {b.SPL_hi:.1f}]", f"{b.stop_rate:.0f}", f"{b.stop_precision:.0f}",
                     f"{b.stop_recall:.0f}", "-" if b.median_collisions is None else f"{b.median_collisions:.0f}",
                     f"{b.steps:.0f}", f"{b.exec_per_call:.1f}"])
    return "Navigator behaviour", tables.Grid(columns=cols, rows=rows), summaries


def _behaviour_text(extra, fmt: str) -> str:
    from ..metrics import tables

    title, grid, _ = extra
    if fmt == "csv":
        return "\n" + tables.render_csv(grid)
    if fmt == "latex":
        return "\n" + tables.render_latex_raw(grid)
    return f"\n**{title}**\n\n" + tables.render_md_raw(grid)

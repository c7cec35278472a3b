"""``panovln eval``: run a policy on benchmark episodes with CGE / fixed-k / random execution."""

from __future__ import annotations

import datetime as _dt
from contextlib import ExitStack

import click

from .common import command_line, config_options, load, policy_overrides

DEFAULT_PRESET = "base/cpu"


def default_out() -> str:
    return f"runs/eval-{_dt.datetime.now(_dt.timezone.utc).strftime('%Y%m%d-%H%M%S')}"


def flag_overrides(bench, split, cge, fixed, random_, policy, checkpoint, sim, episodes, workers,
                   batch=None) -> list[str]:
    extra = []
    if bench:
        extra.append(f"bench.name={bench}")
    if split:
        extra.append(f"bench.split={split}")
    chosen = [n for n, v in (("--cge", cge), ("--fixed", fixed is not None), ("--random", random_)) if v]
    if len(chosen) > 1:
        raise click.UsageError(f"choose one execution strategy, not {' and '.join(chosen)}")
    if cge:
        extra.append("cge.strategy=cge")
    elif fixed is not None:
        extra += ["cge.strategy=fixed", f"cge.fixed_k={fixed}"]
    elif random_:
        extra.append("cge.strategy=random")
    extra += policy_overrides(policy, checkpoint)
    if sim:
        extra.append(f"sim.backend={sim}")
    if episodes is not None:
        extra.append(f"bench.episodes={episodes}")
    if workers is not None:
        extra.append(f"eval.workers={workers}")
    if batch is not None:
        extra.append(f"eval.batch={batch}")
    return extra


def default_policy_overrides(config, overrides, extra) -> tuple[list[str], str | None]:
    """With no policy chosen anywhere, use a shipped checkpoint, else the oracle (with a notice)."""
    if config is not None or any(o.startswith(("policy.name=", "policy.checkpoint="))
                                 for o in [*overrides, *extra]):
        return [], None
    from ..policy.shipped import SHIPPED_VERIFIER_THRESHOLD, shipped_checkpoint, shipped_verifier

    ck = shipped_checkpoint()
    if ck is not None:
        more = ["policy.name=panovln", f"policy.checkpoint={ck}"]
        ver = shipped_verifier()
        with_ver = ""
        given = [*overrides, *extra]
        if ver is not None and not any(o.startswith("policy.stop_verifier=") for o in given):  # null: off
            more.append(f"policy.stop_verifier={ver}")
            if not any(o.startswith("policy.stop_verifier_threshold=") for o in given):
                more.append(f"policy.stop_verifier_threshold={SHIPPED_VERIFIER_THRESHOLD}")
            with_ver = f" with the stop verifier {ver} (--set policy.stop_verifier=null: without)"
        return more, (
            f"no --policy or --checkpoint given: evaluating the shipped tiny CPU policy {ck}{with_ver} (trained on "
            "synthetic houses, see its README.md; --policy oracle|random|forward for the reference policies)")
    return ["policy.name=oracle"], ("no --policy or --checkpoint given: evaluating the 'oracle' reference policy "
                                    "(use --checkpoint DIR for a PanoVLN model, e.g. the tiny CPU one in "
                                    "checkpoints/tiny-synthetic-depth of the source tree)")


@click.command("eval")
@config_options(default_config=None)
@click.option("--bench", type=click.Choice(["synthetic", "r2r", "rxr"]), default=None,
              help="benchmark (default: synthetic, built on first use)")
@click.option("--split", default=None, help="split (default: val_unseen)")
@click.option("--cge", "cge", is_flag=True, help="confidence-guided execution (Eq. 3; default)")
@click.option("--fixed", "fixed", type=click.IntRange(1), default=None, metavar="K", help="execute K actions per call")
@click.option("--random", "random_", is_flag=True, help="execute a random 1..H prefix per call")
@click.option("--policy", default=None, help="oracle | random | forward | panovln")
@click.option("--checkpoint", default=None, type=click.Path(), help="trained PanoVLN checkpoint directory")
@click.option("--sim", type=click.Choice(["mesh", "habitat"]), default=None, help="simulator backend")
@click.option("--episodes", type=click.IntRange(1), default=None, help="evaluate only the first N episodes")
@click.option("--workers", type=click.IntRange(1), default=None, help="local worker processes")
@click.option("--batch", type=click.IntRange(1), default=None, metavar="K",
              help="episodes advanced together per process, one batched policy call for their K calls "
                   "(default eval.batch = 8; 1 = one at a time); combines with --workers")
@click.option("--dataset", type=click.Path(file_okay=False), default=None,
              help="a dataset directory from 'panovln build-data' (use with --split train)")
@click.option("--scenes-dir", type=click.Path(file_okay=False), default=None,
              help="R2R-CE/RxR-CE scenes: the directory holding mp3d/<scan>/<scan>.glb (default data/scene_datasets)")
def eval_cmd(config, overrides, out, bench, split, cge, fixed, random_, policy, checkpoint, sim, episodes,
             workers, batch, dataset, scenes_dir) -> None:
    """Run a policy on benchmark episodes and write RUN/episodes.jsonl + summary.json.

    Re-running into the same --out resumes (finished episodes are skipped). Under torchrun or
    SLURM every rank takes its share of the episodes (sharded by scene).
    """
    from ..console import console, plain, progress, stdout, table
    from ..evaluation.evaluate import evaluate
    from ..metrics.recompute import strategy_label
    from ..metrics.tables import RunRow, display_rows, run_grid

    extra = flag_overrides(bench, split, cge, fixed, random_, policy, checkpoint, sim, episodes, workers, batch)
    if dataset:
        extra.append(f"bench.dataset={dataset}")
    if scenes_dir:
        extra += [f"bench.scenes_dir={scenes_dir}", f"sim.scenes_dir={scenes_dir}"]
    more, notice = default_policy_overrides(config, overrides, extra)
    loaded = load(config if config is not None else DEFAULT_PRESET, overrides, [*more, *extra])
    cfg = loaded.config
    from ..bench import synthetic_status
    from ..bench.paths import check_benchmark_scenes
    from ..policy.base import check_policy_config

    check_policy_config(loaded)  # policy.name / policy.checkpoint, before the benchmark and the run directory

    check_benchmark_scenes(cfg)  # R2R-CE/RxR-CE scenes exist, before the run directory and the model
    out = out or default_out()
    if notice:
        console.print(f"[yellow]note:[/] {notice}", highlight=False)
    console.print(f"eval: {cfg.policy.name} on {cfg.bench.dataset or cfg.bench.name}/{cfg.bench.split} ({cfg.sim.backend}), "
                  f"{strategy_label(cfg.model_dump(mode='json'))} -> {out}", highlight=False, markup=False, soft_wrap=True)

    # what to say if the synthetic benchmark gets built (first use, incomplete, older generator)
    build_note = synthetic_status(cfg).notice() if cfg.bench.name == "synthetic" and not cfg.bench.dataset else None
    with ExitStack() as stack, ExitStack() as data_stack:
        bars: dict = {}

        def data_progress(done: int, total: int, info: str = "") -> None:
            if "data" not in bars:
                if build_note:
                    plain(build_note)
                bars["data"] = [data_stack.enter_context(progress("synthetic benchmark", total)), 0]
            upd, last = bars["data"]
            upd(advance=done - last, info=info, total=total)
            bars["data"][1] = done

        def on_progress(done: int, total: int, info: str) -> None:
            if "eval" not in bars:
                data_stack.close()  # one live display at a time
                bars["eval"] = [stack.enter_context(progress("episodes", total)), 0]
            upd, last = bars["eval"]
            upd(advance=done - last, info=info)
            bars["eval"][1] = done

        from ..evaluation.distributed import detect_world

        lead = detect_world()[0] == 0  # under torchrun / srun only rank 0 draws progress bars
        result = evaluate(loaded, out, progress=on_progress if lead else None, command=command_line(),
                          data_progress=data_progress if lead else None)
    if result.summary is None:
        console.print(f"rank {result.rank}/{result.world}: share done ({result.done}/{result.total} episodes in "
                      f"{out}); the last rank to finish writes summary.json", highlight=False, markup=False, soft_wrap=True)
        return
    row = RunRow(str(out), cfg.bench.name, strategy_label(cfg.model_dump(mode="json")), result.summary)
    cols, cells = display_rows(run_grid([row], extras=True))
    stdout.print(table(f"{cfg.policy.name} · {cfg.bench.dataset or cfg.bench.name}/{cfg.bench.split}", ["metric", "value"],
                       list(zip(cols[1:], cells[0][1:]))))
    if result.summary.invalid:
        console.print(f"[yellow]{result.summary.invalid} episode(s) with a non-finite distance (unreachable goal)"
                      " — counted in the rates, excluded from the NE mean[/]")
    plain(f"run directory: {out}")

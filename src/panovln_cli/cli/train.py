"""``panovln train``: fine-tune the policy on H-action targets (Eq. 1); torchrun; DAgger rounds;
``--geometry-pretrain``: pretrain the tiny PanoVGGT geometry encoder on synthetic RGB → range panoramas."""

from __future__ import annotations

import click

from .common import command_line, config_options, load

DEFAULT_PRESET = "smoke/train-tiny"
GEOMETRY_PRESET = "smoke/pretrain-panovggt-tiny"  # the default config of --geometry-pretrain


def _child_args(config, overrides, out, resume, dagger, max_steps, horizon, observation, sampling) -> list[str]:
    args: list[str] = []
    if config:
        args += ["-c", config]
    for o in overrides:
        args += ["--set", o]
    if out:
        args += ["--out", out]
    if resume:
        args.append("--resume")
    if dagger is not None:
        args += ["--dagger", str(dagger)]
    if max_steps is not None:
        args += ["--max-steps", str(max_steps)]
    if horizon is not None:
        args += ["--horizon", str(horizon)]
    if observation:
        args += ["--observation", observation]
    if sampling:
        args += ["--sampling", sampling]
    return args


@click.command("train")
@config_options(default_config=DEFAULT_PRESET)
@click.option("--resume", is_flag=True, help="continue from OUT/checkpoints/latest (same loss sequence)")
@click.option("--dagger", "dagger", type=click.IntRange(0), default=None, metavar="ROUNDS",
              help="DAgger rounds after the expert phase (overrides train.dagger_rounds)")
@click.option("--max-steps", type=click.IntRange(1), default=None, help="stop after this many optimizer steps")
@click.option("--horizon", type=click.IntRange(1), default=None, help="prediction horizon H (policy.horizon)")
@click.option("--observation", type=click.Choice(["erp", "perspective"]), default=None,
              help="observation mode (policy.observation)")
@click.option("--sampling", type=click.Choice(["decision", "random"]), default=None,
              help="training-state selection (data.sampling)")
@click.option("--nproc-per-node", type=click.IntRange(1), default=None,
              help="re-launch under torchrun with this many processes per node")
@click.option("--nnodes", type=click.IntRange(1), default=1, show_default=True, help="number of nodes (torchrun)")
@click.option("--node-rank", type=click.IntRange(0), default=0, show_default=True, help="this node's rank")
@click.option("--rdzv-endpoint", default=None, metavar="HOST:PORT", help="rendezvous endpoint (multi-node)")
@click.option("--geometry-pretrain", is_flag=True,
              help="instead of the policy, pretrain the tiny PanoVGGT geometry encoder on synthetic RGB -> range "
                   f"panoramas (geometry_pretrain.*; default preset {GEOMETRY_PRESET}; --max-steps sets "
                   "geometry_pretrain.steps; --out defaults to geometry_pretrain.out)")
@click.option("--average", "average", multiple=True, metavar="CKPT",
              help="instead of training, write the uniform mean of the weights of these policy checkpoints (two "
                   "or more, one run; repeat the option) to --out")
@click.pass_context
def train(ctx, config, overrides, out, resume, dagger, max_steps, horizon, observation, sampling,
          nproc_per_node, nnodes, node_rank, rdzv_endpoint, geometry_pretrain, average) -> None:
    """Fine-tune the policy on action sequences (teacher forcing, Eq. 1).

    \b
    panovln train -c smoke/train-tiny --out runs/tiny
    panovln train -c tables/train-r2r-rxr --out runs/main --nproc-per-node 8
    torchrun --nproc-per-node 8 -m panovln_cli train -c tables/train-r2r-rxr --out runs/main
    panovln train --geometry-pretrain --out runs/panovggt-tiny-depth
    panovln train --average RUN/checkpoints/step-018000 --average RUN/checkpoints/step-020000 --out RUN/avg
    """
    if average:
        _run_average(average, out, resume or dagger is not None or max_steps is not None or geometry_pretrain)
        return
    if geometry_pretrain:
        bad = [f for f, v in (("--dagger", dagger), ("--horizon", horizon), ("--observation", observation),
                              ("--sampling", sampling), ("--nproc-per-node", nproc_per_node)) if v is not None]
        if bad or nnodes > 1:
            raise click.UsageError(f"--geometry-pretrain runs on one process and trains no policy: drop "
                                   f"{', '.join(bad or ['--nnodes'])}")
        from click.core import ParameterSource

        if ctx.get_parameter_source("config") == ParameterSource.DEFAULT:
            config = GEOMETRY_PRESET
        loaded = load(config, overrides, extra=[f"geometry_pretrain.steps={max_steps}"] if max_steps else [])
        _run_geometry_pretrain(loaded, out, resume)
        return
    extra = []
    if max_steps is not None:
        extra.append(f"train.max_steps={max_steps}")
    if horizon is not None:
        extra.append(f"policy.horizon={horizon}")
    if observation:
        extra.append(f"policy.observation={observation}")
    if sampling:
        extra.append(f"data.sampling={sampling}")
    if dagger is not None:
        extra.append(f"train.dagger_rounds={dagger}")
    loaded = load(config, overrides, extra=extra)  # validate before launching anything
    from ..policy.base import check_policy_config

    check_policy_config(loaded)  # an initial policy.checkpoint exists, before the run directory
    from ..tracking import require_tracker, train_tracker_kind

    require_tracker(train_tracker_kind(loaded.config.train), "train")  # a missing extra fails before any work
    from ..training.launch import LaunchSpec, launch, needs_launch

    spec = None
    if nproc_per_node is not None or nnodes > 1:
        spec = LaunchSpec(nproc_per_node=nproc_per_node or 1, nnodes=nnodes, node_rank=node_rank,
                          rdzv_endpoint=rdzv_endpoint)
        spec.validate()
    if needs_launch(spec):
        from ..console import console

        args = _child_args(config, overrides, out, resume, dagger, max_steps, horizon, observation, sampling)
        console.print(f"launching torchrun: {spec.nproc_per_node} processes x {spec.nnodes} nodes")
        code = launch(spec, args)
        if code != 0:
            raise click.exceptions.Exit(code)
        return
    _run(loaded, out, resume)


def _run_average(sources, out, other_flags: bool) -> None:
    if other_flags:
        raise click.UsageError("--average trains nothing: drop --resume, --dagger, --max-steps and "
                               "--geometry-pretrain")
    if not out:
        raise click.UsageError("--average needs --out DIR for the averaged checkpoint")
    from ..console import stdout
    from ..training.averaging import average_checkpoints

    res = average_checkpoints(list(sources), out)
    stdout.print(f"averaged {len(res['sources'])} checkpoints ({res['averaged_parameters']:,} parameters): "
                 f"{res['out']}")


def _run(loaded, out, resume) -> None:
    from pathlib import Path

    from ..console import Tracker, console, stdout
    from ..distributed import world
    from ..training.api import default_out, run_training
    from ..training.distributed import TRAIN_LAUNCHERS

    out_dir = Path(out) if out else default_out(loaded.config)
    is_main = world(launchers=TRAIN_LAUNCHERS).is_main
    with Tracker(enabled=is_main) as cb:  # one bar per phase ("render: ...", "train: ...")
        result = run_training(loaded, out_dir, resume=resume, progress=cb, command=command_line(),
                              announce=(console.print if is_main else None))
    if is_main:
        if not result.losses:  # --resume on a run that had already finished: nothing was trained
            stdout.print(f"already trained: {result.steps}/{result.total_steps} steps were done before this "
                         f"call (--resume found a finished run); raise train.max_steps or train.epochs to "
                         f"train further, or use a new --out")
        else:
            stdout.print(f"trained {result.steps}/{result.total_steps} steps; loss {result.losses[0]:.4f} -> "
                         f"{result.losses[-1]:.4f}; {result.samples_per_s:.2f} samples/s")
        if result.final_dir:
            stdout.print(f"checkpoint: {result.final_dir}")


def _run_geometry_pretrain(loaded, out, resume) -> None:
    from ..console import Tracker, plain, stdout, table
    from ..training.geometry_pretrain import run_geometry_pretrain

    with Tracker() as cb:
        res = run_geometry_pretrain(loaded, out, resume=resume, progress=cb, command=command_line())
    m, v = res.metrics, res.metrics["val_dev"]
    rows = [(name, f"{r['abs_rel']:.4f}", f"{r['rmse_m']:.3f}", f"{100 * r['delta1']:.1f}")
            for name, r in (("model (val_dev)", v["model"]), ("row-median baseline", v.get("row_median")),
                            ("constant-median baseline", v.get("constant_median")),
                            ("model (train subset)", m["train_subset"]["model"])) if r]
    stdout.print(table(f"depth on {v['samples']} val_dev panoramas of {len(v['houses'])} unseen houses",
                       ["", "AbsRel", "RMSE (m)", "delta<1.25 (%)"], rows))
    t = m["train"]
    stdout.print(f"trained {t['steps']} steps on {t['samples']} panoramas of {t['houses']} houses; loss "
                 f"{t['loss_first']:.4f} -> {t['loss_last']:.4f}; {m['wall_time_s']['total']:.0f} s")
    plain(f"encoder: {res.weights}\nmetrics: {res.out / 'metrics.json'}\nuse it in the policy: "
          + " ".join(f"--set {o}" for o in m["policy_overrides"]), err=False)

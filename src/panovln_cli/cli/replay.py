"""``panovln replay``: re-render logged episodes and trials, draw the paper's plots and attention cases."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ..errors import ConfigError
from .common import config_options, load

EXAMPLES = """
\b
Examples:
  panovln replay runs/eval --episode 12 [--video]        map + strip + case figure (+ mp4)
  panovln replay runs/eval --episode 12 --rerun ep12.rrd  + a Rerun recording (pip install "panovln[rerun]")
  panovln replay runs/eval --html [--episodes failures]  RUN/report/index.html (offline HTML report)
  panovln replay --trial trials/hallway_01.jsonl         robot trial timeline + odometry
  panovln replay --plot uncertainty runs/eval            uncertainty.png + .csv
  panovln replay --plot horizon runs/h4_erp runs/h18_erp runs/h4_persp …
  panovln replay --plot data-scale runs/ours_4k runs/r2r_4k …
  panovln replay --plot turns data/train/stats.json
  panovln replay --attention ckpt_h4 ckpt_h18 --image pano.png --instruction "…" [--clause "…"]
  panovln replay --attention ckpt_h4 ckpt_h18 runs/eval --episode 12 --step 30
"""


def _csv_ints(value: str | None) -> list[int] | None:
    if not value:
        return None
    try:
        return [int(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter("expected comma-separated integers, e.g. 0,12,30") from None


@click.command("replay", epilog=EXAMPLES)
@click.argument("inputs", nargs=-1, metavar="[RUN|STATS]...")
@click.option("--episode", "episode", default=None, help="episode id to replay from RUN")
@click.option("--html", "html", is_flag=True, default=False, help="write the HTML report RUN/report/index.html")
@click.option(
    "--episodes",
    "episodes",
    default=None,
    metavar="N|failures|all",
    help="episodes the --html report renders (default 20; the table lists all)",
)
@click.option("--video", is_flag=True, default=False, help="also write video.mp4 (one frame per position)")
@click.option(
    "--rerun",
    "rerun",
    default=None,
    type=click.Path(dir_okay=False),
    metavar="FILE.rrd",
    help="--episode: also write a Rerun recording (frames, depth, map, plans per step; the rerun extra)",
)
@click.option(
    "--steps", default=None, metavar="I,J,…", help="positions to mark instead of evenly spread calls"
)
@click.option("--markers", type=int, default=None, help="number of numbered observations (default 4)")
@click.option(
    "--scenes-dir",
    default=None,
    type=click.Path(),
    help="scenes directory (default: the run's benchmark scenes / sim.scenes_dir)",
)
@click.option(
    "--trial",
    "trials",
    multiple=True,
    type=click.Path(dir_okay=False),
    help="robot trial log TRIAL.jsonl (repeatable)",
)
@click.option(
    "--frame",
    type=click.Choice(["auto", "y-up", "z-up"]),
    default="auto",
    show_default=True,
    help="odometry axes of the trial logs",
)
@click.option(
    "--plot",
    "plot",
    default=None,
    metavar="NAME",
    help="uncertainty | horizon | data-scale | turns (from the RUNs / stats files)",
)
@click.option("--metric", default="SR", show_default=True, help="summary.json key for horizon / data-scale")
@click.option(
    "--attention",
    "attention",
    multiple=True,
    metavar="CKPT",
    help="policy checkpoint for the attention figure; a second one may follow as an argument",
)
@click.option("--image", default=None, type=click.Path(dir_okay=False), help="ERP image for --attention")
@click.option("--instruction", default=None, help="instruction for --attention")
@click.option(
    "--clause", default=None, help="route clause to highlight (default: the instruction's first clause)"
)
@click.option(
    "--step", "step", type=int, default=None, help="position index in RUN/--episode for --attention"
)
@config_options()
def replay(
    inputs: tuple[str, ...],
    episode: str | None,
    html: bool,
    episodes: str | None,
    video: bool,
    rerun: str | None,
    steps: str | None,
    markers: int | None,
    scenes_dir: str | None,
    trials: tuple[str, ...],
    frame: str,
    plot: str | None,
    metric: str,
    attention: tuple[str, ...],
    image: str | None,
    instruction: str | None,
    clause: str | None,
    step: int | None,
    config: str | None,
    overrides: tuple[str, ...],
    out: str | None,
) -> None:
    """Re-render a logged episode (map, strip, case figure, mp4), a robot trial, a plot or attention."""
    _check_modes(episode, html, rerun, trials, plot, attention)
    loaded = load(config, overrides)
    rc = loaded.config.replay
    if attention:
        return _attention(inputs, episode, attention, image, instruction, clause, step, scenes_dir, loaded, out)
    if plot is not None:
        return _plot(inputs, plot, metric, rc, out)
    if html:
        _html_report(inputs, episodes, video or rc.video, scenes_dir, rc, out)
        return
    if episodes is not None:
        raise ConfigError(
            "--episodes bounds the --html report", where="--episodes", fix="add --html, or use --episode ID"
        )
    if trials:
        return _trials(trials, frame, markers, rc, out)
    _episode(inputs, episode, video, rerun, steps, markers, scenes_dir, rc, out)


def _check_modes(episode: str | None, html: bool, rerun: str | None, trials: tuple[str, ...], plot: str | None,
                 attention: tuple[str, ...]) -> None:
    """Exactly one mode; --rerun only with --episode."""
    modes = [
        m
        for m, on in (
            ("--attention", bool(attention)),
            ("--plot", plot is not None),
            ("--trial", bool(trials)),
            ("--episode", episode is not None and not attention),
            ("--html", html),
        )
        if on
    ]
    if len(modes) != 1:
        raise ConfigError(
            "choose exactly one of --episode, --html, --trial, --plot, --attention"
            + (f" (got {', '.join(modes)})" if modes else ""),
            where="panovln replay",
            fix="see 'panovln replay --help' for examples",
        )
    if rerun is not None and (episode is None or attention):
        raise ConfigError(
            "--rerun records one replayed episode",
            where="--rerun",
            fix="use it with RUN --episode ID (robot trials: panovln serve-robot --sim/--go2 … --rerun FILE.rrd)",
        )


def _attention(inputs: tuple[str, ...], episode: str | None, attention: tuple[str, ...], image: str | None,
               instruction: str | None, clause: str | None, step: int | None, scenes_dir: str | None, loaded: Any,
               out: str | None) -> None:
    from ..console import plain
    from ..replay.attention_figure import attention_case

    rc = loaded.config.replay
    # `--attention A B …`: positional arguments are further checkpoints, except the last one
    # when --episode names an episode of it (then it is the RUN)
    extra = list(inputs)
    run = extra.pop() if episode is not None and extra else None
    ckpts = [*attention, *extra]
    if len(ckpts) > 2:
        raise ConfigError(
            f"--attention takes one or two checkpoints, got {len(ckpts)}",
            where="--attention",
            fix="pass CKPT [CKPT2] (and RUN last when using --episode)",
        )
    res = attention_case(
        ckpts,
        out or "attention",
        image=image,
        instruction=instruction,
        clause=clause,
        run=run,
        episode=episode,
        step=step,
        policy_cfg=loaded.config.policy,
        replay_cfg=rc,
        scenes_dir=scenes_dir,
    )
    plain(str(res["png"]), err=False)


def _plot(inputs: tuple[str, ...], plot: str, metric: str, rc: Any, out: str | None) -> None:
    from ..console import plain
    from ..replay.plots import make_plot

    res = make_plot(
        plot,
        list(inputs),
        out or "figures",
        metric=metric,
        dpi=rc.dpi,
        bin_deg=rc.turn_bin_deg,
        min_deg=rc.turn_min_deg,
    )
    plain(str(res["png"]), err=False)
    plain(str(res["csv"]), err=False)


def _trials(trials: tuple[str, ...], frame: str, markers: int | None, rc: Any, out: str | None) -> None:
    from ..console import plain
    from ..replay.trial import render_trial

    for t in trials:
        tp = Path(t)
        target = (Path(out) / f"{tp.stem}.png") if out else tp.with_suffix(".png")
        res = render_trial(target, tp, frame=frame, dpi=rc.dpi, markers=markers or rc.markers)  # type: ignore[arg-type]
        plain(str(res["path"]), err=False)


def _episode(inputs: tuple[str, ...], episode: str | None, video: bool, rerun: str | None, steps: str | None,
             markers: int | None, scenes_dir: str | None, rc: Any, out: str | None) -> None:
    from ..console import Tracker, plain
    from ..replay.episode import replay_episode

    if len(inputs) != 1:
        raise ConfigError(
            "--episode replays one RUN directory",
            where="RUN",
            fix="pass exactly one eval run directory: panovln replay RUN --episode ID",
        )
    with_video = video or rc.video
    phases = int(with_video) + int(rerun is not None)  # each renders one frame per position
    with Tracker("video frames" if phases == 1 and with_video else "frames", phases=phases) as cb:
        res = replay_episode(
            inputs[0],
            episode,
            out,
            scenes_dir=scenes_dir,
            video=with_video,
            markers=markers,
            steps=_csv_ints(steps),
            replay_cfg=rc,
            progress=cb if phases else None,
            rerun=rerun,
        )
    for key in ("topdown", "strip", "case", "video", "rerun"):
        if key in res:
            plain(str(res[key]), err=False)
    t = res["timing"]
    plain(
        f"replayed episode {res['episode_id']}: markers at {res['markers']}"
        + (f", {res['frames']} frames in {t['video_s']:.1f} s" if "video" in res else "")
        + (f", Rerun recording of {res['rerun_steps']} steps in {t['rerun_s']:.1f} s" if "rerun" in res else "")
    )


def _html_report(inputs: tuple[str, ...], episodes: str | None, video: bool, scenes_dir: str | None,
                 rc: object, out: str | None) -> None:
    from ..console import Tracker, plain
    from ..replay.report import build_report, parse_episode_bound
    from ..rundir import RunDir

    if len(inputs) != 1:
        raise ConfigError(
            "--html reports one RUN directory",
            where="RUN",
            fix="pass exactly one eval run directory: panovln replay RUN --html",
        )
    bound = parse_episode_bound(episodes)  # bad --episodes fails before any work
    run = RunDir(inputs[0])
    with Tracker("report episodes") as cb:
        res = build_report(run, out, episodes=bound, video=video, scenes_dir=scenes_dir, replay_cfg=rc, progress=cb)
    plain(str(res["index"]), err=False)
    plain(f"report of {res['episodes']} episodes ({res['rendered']} rendered): {res['index']}")

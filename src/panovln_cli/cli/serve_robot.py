"""``panovln serve-robot``: the policy server, the Go2 client loop, or a simulated robot."""

from __future__ import annotations

import datetime as _dt
import os
import sys

import click

from .common import command_line, config_options, load, policy_overrides

SIM_DEFAULT_PRESET = "base/cpu"


def _default_out(kind: str) -> str:
    return f"runs/trial-{kind}-{_dt.datetime.now(_dt.timezone.utc).strftime('%Y%m%d-%H%M%S')}"


def mode_overrides(*, policy, checkpoint, host, port, server_url, setting, asynchronous, camera, iface) -> list[str]:
    extra = policy_overrides(policy, checkpoint)
    for key, val in (("host", host), ("port", port), ("server_url", server_url), ("setting", setting),
                     ("camera", camera), ("network_interface", iface)):
        if val is not None:
            extra.append(f"robot.{key}={val}")
    if asynchronous is not None:
        extra.append(f"robot.asynchronous={'true' if asynchronous else 'false'}")
    return extra


def _token(cfg) -> str | None:
    env = cfg.robot.token_env
    return os.environ.get(env) if env else None


def _ask_operator(res):
    """Prompt for the operator's judgement at the end of a real trial (only on a TTY)."""
    if not sys.stdin.isatty():
        return None, None
    from ..console import console

    console.print(f"[bold]trial ended[/] ({res.reason}; {res.calls} calls, {res.steps} actions)")
    success = click.confirm("did the robot reach the goal (success)?", default=False, err=True)
    raw = click.prompt("final distance to the goal in metres (blank: unknown)", default="", show_default=False,
                       err=True)
    try:
        ne = float(raw) if raw.strip() else None
    except ValueError:
        ne = None
    return success, ne


@click.command("serve-robot")
@click.option("--server", "mode", flag_value="server", help="serve the policy over HTTP (DESIGN §4.6)")
@click.option("--go2", "mode", flag_value="go2", help="drive a Unitree Go2 with the panoramic camera")
@click.option("--sim", "mode", flag_value="sim", help="drive a simulated robot on a benchmark episode")
@click.option("--policy", default=None, metavar="NAME", help="server: a reference policy (oracle, random, forward)")
@click.option("--checkpoint", default=None, metavar="DIR", help="server: a trained panovln checkpoint")
@click.option("--host", default=None, help="server: bind address [robot.host = 127.0.0.1]")
@click.option("--port", type=int, default=None, help="server: port [robot.port = 8765]; 0 picks a free one")
@click.option("--server-url", default=None, metavar="URL", help="client: the policy server [robot.server_url]")
@click.option("--instruction", default=None, help="client: the navigation instruction (--sim: the episode's)")
@click.option("--setting", default=None, help="client: setting name for per-setting SR/NE (Hallway, Office, …)")
@click.option("--episode", default=None, metavar="ID",
              help="--sim: the benchmark episode to run; --server --policy oracle: the episode to bind to")
@click.option("--success/--failure", "success", default=None, help="client: the operator's judgement")
@click.option("--ne", type=float, default=None, metavar="M", help="client: final distance to the goal (m)")
@click.option("--async/--sync", "asynchronous", default=None,
              help="client: request the next plan while the current prefix still executes [sync]")
@click.option("--camera", default=None, metavar="SRC", help="--go2: device index, video file or RTSP URL")
@click.option("--iface", default=None, metavar="NAME", help="--go2: network interface of the DDS link")
@click.option("--rerun", "rerun", default=None, type=click.Path(dir_okay=False), metavar="FILE.rrd",
              help="--go2/--sim: record the trial live for the Rerun viewer (pip install \"panovln[rerun]\")")
@config_options()
def serve_robot(mode, policy, checkpoint, host, port, server_url, instruction, setting, episode, success, ne,
                asynchronous, camera, iface, rerun, config, overrides, out) -> None:
    """Serve the policy (--server), or run one trial on a Go2 (--go2) or a simulated robot (--sim).

    \b
      panovln serve-robot --server --checkpoint DIR [--host 127.0.0.1] [--port 8765]
      panovln serve-robot --go2 --server-url http://GPU:8765 --instruction "…" --setting Hallway --out DIR
      panovln serve-robot --sim --episode 3 --server-url http://127.0.0.1:8765 [--async] --out DIR
      panovln serve-robot --sim --episode 3 … --rerun DIR/trial.rrd    (a live Rerun recording)

    Each trial writes DIR/TRIAL.jsonl; 'panovln metrics --realworld DIR/TRIAL.jsonl' reads it.
    """
    if mode is None:
        raise click.UsageError("choose a mode: --server, --go2 or --sim")
    if mode == "go2" and not instruction:
        raise click.UsageError("--go2 needs --instruction \"…\"")
    if mode == "sim" and not episode:
        raise click.UsageError("--sim needs --episode ID (an episode of the configured benchmark)")
    if mode == "server" and rerun:
        raise click.UsageError("--rerun records a trial: use it with --go2 or --sim")
    extra = mode_overrides(policy=policy, checkpoint=checkpoint, host=host, port=port, server_url=server_url,
                           setting=setting, asynchronous=asynchronous, camera=camera, iface=iface)
    sim_like = mode == "sim" or episode is not None
    loaded = load(config if config or not sim_like else SIM_DEFAULT_PRESET, overrides, extra)
    cfg = loaded.config
    from rich.markup import escape

    from ..console import console, plain

    if mode == "server":
        from ..policy.base import check_policy_config

        check_policy_config(loaded)  # before the model is built and the port is bound
    if mode == "server" and cfg.policy.name == "panovln" and not cfg.policy.checkpoint and not cfg.policy.tiny:
        raise click.UsageError("--server needs --checkpoint DIR (or policy.checkpoint in the preset) or --policy "
                               "NAME; an untrained full-size model is not served")

    if mode == "server":
        from ..robot.launch import build_server_app
        from ..robot.server import serve

        app, model_id = build_server_app(cfg, episode)
        rc = cfg.robot
        if rc.host not in ("127.0.0.1", "localhost", "::1") and not rc.token_env:
            console.print(f"[yellow]warning:[/] listening on {rc.host} without a bearer token "
                          "(set robot.token_env)")

        def ready(h, p):
            console.print(f"serving [bold]{escape(str(model_id))}[/] on http://{h}:{p} (POST /v1/plan, "
                          "GET /v1/health); Ctrl-C stops", highlight=False)

        serve(app, rc.host, rc.port, on_ready=ready)
        return

    from ..robot.launch import check_out_dir, run_go2_trial, run_sim_trial
    from ..rundir import prepare_run_dir

    if rerun:
        from ..replay.rerun_log import import_rerun

        import_rerun("--rerun trial recordings")  # before the run directory is made

    out_dir = check_out_dir(out or _default_out(mode))
    prepare_run_dir(out_dir, loaded, command=command_line())
    if mode == "sim":
        res = run_sim_trial(cfg, episode, out_dir, instruction=instruction, setting=setting,
                            server_url=server_url, token=_token(cfg), success=success, ne=ne, rerun=rerun)
    else:
        res = run_go2_trial(cfg, instruction, out_dir, setting=setting, server_url=server_url, token=_token(cfg),
                            success=success, ne=ne, ask=_ask_operator, rerun=rerun)
    ne_txt = f"{res.ne:.2f} m" if res.ne is not None else "?"
    aborted = res.reason == "abort"  # the error below carries the detail: say it once
    plain(f"trial ended: {res.reason}; {res.calls} calls, {res.steps} actions, {res.elapsed_s:.1f} s; "
          f"success={res.success} NE={ne_txt}" + (f"\n  detail: {res.detail}" if res.detail and not aborted else ""))
    plain(f"trial log: {res.log_path}")
    if rerun:
        plain(f"Rerun recording: {rerun}")
    error = res.abort_error(cfg.robot.server_url)
    if error is not None:
        raise error

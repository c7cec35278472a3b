"""Root group and the single error boundary."""

from __future__ import annotations

import sys
import traceback

import click

from .. import __version__
from ..errors import PanovlnError

# subcommand name -> (module, attribute, one-line purpose); modules are imported lazily
SUBCOMMANDS = {
    "build-data": ("build_data", "build_data",
                   "Build training data (decision-centric routes, instructions) or the synthetic benchmark."),
    "train": ("train", "train", "Fine-tune the VLM policy on action sequences (single process or torchrun)."),
    "eval": ("eval_cmd", "eval_cmd", "Run a policy on benchmark episodes with CGE / fixed-k / random execution."),
    "serve-robot": ("serve_robot", "serve_robot",
                    "Serve the policy over HTTP, or drive a Unitree Go2 / simulated robot with it."),
    "replay": ("replay", "replay", "Re-render logged episodes and trials: maps, panorama strips, videos, plots."),
    "metrics": ("metrics", "metrics", "Recompute and tabulate navigation and real-world metrics from logs."),
    "presets": ("presets", "presets", "List or show the shipped YAML presets (fully resolved)."),
}


class LazyGroup(click.Group):
    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(SUBCOMMANDS)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in SUBCOMMANDS:
            return None
        mod, attr, _ = SUBCOMMANDS[name]
        import importlib

        return getattr(importlib.import_module(f"panovln_cli.cli.{mod}"), attr)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        # one-line purposes without importing every subcommand module (keeps --help fast)
        rows = [(name, purpose) for name, (_, _, purpose) in SUBCOMMANDS.items()]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="panovln")
@click.option("--debug", is_flag=True, help="show full tracebacks on errors")
@click.pass_context
def cli(ctx: click.Context, debug: bool) -> None:
    """PanoVLN toolkit: panoramic vision-and-language navigation.

    Everything runs on a CPU with no download (embedded simulator, procedural houses, tiny
    models); the same commands scale to habitat-sim, Qwen3.5-4B + PanoVGGT and torchrun.
    """
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug


def _debug_requested(argv: list[str]) -> bool:
    return "--debug" in argv


# third-party chatter kept out of our console unless --debug (set before transformers is imported;
# the user's own settings win)
QUIET_ENV = {"TRANSFORMERS_VERBOSITY": "error", "HF_HUB_DISABLE_PROGRESS_BARS": "1",
             "TRANSFORMERS_NO_ADVISORY_WARNINGS": "1"}


def quiet_third_party() -> None:
    import os
    import warnings

    for k, v in QUIET_ENV.items():
        os.environ.setdefault(k, v)
    warnings.filterwarnings("ignore", category=FutureWarning, module=r"transformers(\..*)?")
    if "transformers" in sys.modules:  # already imported (tests, embedding): tell it directly
        from transformers.utils import logging as tlog

        tlog.set_verbosity_error()
        tlog.disable_progress_bar()


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI and map every failure to one message and an exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = _debug_requested(argv)
    if not debug:
        quiet_third_party()
    try:
        cli.main(args=argv, prog_name="panovln", standalone_mode=False, obj={"argv": argv})
        return 0
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.Abort:
        click.echo("aborted", err=True)
        return 130
    except click.ClickException as exc:  # usage errors: exit 2
        exc.show()
        return exc.exit_code if exc.exit_code else 2
    except PanovlnError as exc:
        if debug:
            traceback.print_exc()
        from ..console import print_error

        print_error(exc)
        return exc.exit_code
    except KeyboardInterrupt:
        click.echo("interrupted", err=True)
        return 130
    except Exception as exc:  # an unexpected failure: runtime error, exit 1
        if debug:
            traceback.print_exc()
        else:
            click.echo(f"internal error: {type(exc).__name__}: {exc}\n  (re-run with --debug for the traceback)",
                       err=True)
        return 1

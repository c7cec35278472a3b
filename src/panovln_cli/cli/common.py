"""Options every subcommand shares: --config/-c, repeatable --set, --out."""

from __future__ import annotations

from collections.abc import Callable
from functools import wraps
from typing import Any

import click


def config_options(*, out: bool = True, default_config: str | None = None) -> Callable:
    def deco(fn: Callable) -> Callable:
        @click.option("-c", "--config", "config", metavar="PRESET_OR_PATH", default=default_config,
                      show_default=bool(default_config),
                      help="preset name (see 'panovln presets list') or YAML file")
        @click.option("--set", "overrides", multiple=True, metavar="dotted.key=value",
                      help="override a config value (YAML scalar); repeatable")
        @wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            return fn(*args, **kwargs)

        if out:
            wrapper = click.option("--out", "out", type=click.Path(file_okay=False), default=None,
                                   help="output directory")(wrapper)
        return wrapper

    return deco


def command_line() -> list[str]:
    """The command as the user typed it, for ``meta.json`` (also when ``main(argv)`` runs in-process)."""
    import sys

    ctx = click.get_current_context(silent=True)
    obj = ctx.find_root().obj if ctx is not None else None
    argv = obj.get("argv") if isinstance(obj, dict) else None
    return ["panovln", *(sys.argv[1:] if argv is None else argv)]


def policy_overrides(policy: str | None, checkpoint: str | None) -> list[str]:
    """``--policy NAME`` / ``--checkpoint DIR`` (which implies the panovln policy) as overrides."""
    if policy and checkpoint and policy != "panovln":
        raise click.UsageError("--checkpoint loads the panovln policy; drop --policy or use --policy panovln")
    if checkpoint:
        return ["policy.name=panovln", f"policy.checkpoint={checkpoint}"]
    return [f"policy.name={policy}"] if policy else []


def load(config: str | None, overrides: tuple[str, ...], extra: list[str] | None = None):
    """Load the config; ``extra`` are overrides derived from convenience flags (applied first)."""
    from ..config import load_config

    return load_config(config, [*(extra or []), *overrides])

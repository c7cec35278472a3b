"""The one error hierarchy of the toolkit.

Every error a user can cause or fix is a :class:`PanovlnError`: it carries *what* went wrong,
*where* (file, field, URL …) and *how to fix it*. The CLI (``panovln_cli.cli``) is the single
boundary that turns them into one message and an exit code: 2 for usage/config/input errors,
1 for runtime failures.
"""

from __future__ import annotations


class PanovlnError(Exception):
    """Base class. ``exit_code`` 1 = runtime failure, 2 = usage / config / input error."""

    exit_code = 1
    kind = "error"

    def __init__(self, what: str, *, where: str | None = None, fix: str | None = None):
        super().__init__(what)
        self.what = what
        self.where = where
        self.fix = fix

    def __str__(self) -> str:  # one clear message: what, where, how to fix
        parts = [self.what]
        if self.where:
            parts.append(f"  where: {self.where}")
        if self.fix:
            parts.append(f"  fix:   {self.fix}")
        return "\n".join(parts)


class ConfigError(PanovlnError):
    """A preset, a config file or a ``--set`` override is invalid."""

    exit_code = 2
    kind = "config error"


class DataError(PanovlnError):
    """An input file (episodes, scenes, checkpoints, logs) is missing or malformed."""

    exit_code = 2
    kind = "data error"


class MissingDependencyError(PanovlnError):
    """An optional dependency (habitat-sim, unitree_sdk2py, …) is not installed."""

    exit_code = 2
    kind = "missing dependency"

    def __init__(self, package: str, *, install: str, purpose: str | None = None):
        what = f"the optional dependency '{package}' is not installed"
        if purpose:
            what += f" (needed for {purpose})"
        super().__init__(what, fix=f"install it with: {install}")
        self.package = package
        self.install = install


class SimulatorError(PanovlnError):
    """The simulator failed at run time (scene cannot be loaded, invalid pose, …)."""

    kind = "simulator error"


class RobotError(PanovlnError):
    """The robot, its camera or its SDK failed at run time."""

    kind = "robot error"


class ServerError(PanovlnError):
    """The policy server could not be reached or answered with an error.

    ``status`` and ``code`` are the HTTP status and the JSON ``error`` code of an error answer
    (DESIGN §4.6), ``None`` when there was no answer."""

    kind = "server error"

    def __init__(self, what: str, *, where: str | None = None, fix: str | None = None,
                 status: int | None = None, code: str | None = None):
        super().__init__(what, where=where, fix=fix)
        self.status = status
        self.code = code


class ServerUnreachableError(ServerError):
    """No connection to the policy server (not started, wrong URL, network down)."""


class NotImplementedYetError(PanovlnError):
    """A subcommand whose engine has not landed yet."""

    kind = "not implemented yet"

"""The trained checkpoint ``panovln eval`` uses when no policy is chosen: the tiny CPU navigator of the
source tree (``checkpoints/tiny-synthetic-depth``, ``commands/train_navigator.sh``; it reads the
simulator's depth, so it is for simulators, not robots), looked up relative to the working directory,
then next to this source tree (editable installs). ``checkpoints/tiny-synthetic`` (RGB only,
``commands/train_tiny.sh``) is the small policy the robot server tests and benchmarks serve.

With it, ``panovln eval`` runs the shipped stop verifier (``policy.stop_verifier``,
``checkpoints/tiny-goal-room-verifier``: a goal-room head that vetoes stops outside the instruction's goal
room) at the threshold selected on val_dev, found the same way."""

from __future__ import annotations

from pathlib import Path

SHIPPED_CHECKPOINT = "checkpoints/tiny-synthetic-depth"
SHIPPED_VERIFIER = "checkpoints/tiny-goal-room-verifier"
SHIPPED_VERIFIER_THRESHOLD = 0.9  # selected on val_dev (checkpoints/tiny-goal-room-verifier/README.md)
_SOURCE_TREE = Path(__file__).resolve().parents[3]
DEFAULT_CHECKPOINTS: tuple[str, ...] = (SHIPPED_CHECKPOINT, str(_SOURCE_TREE / SHIPPED_CHECKPOINT))
DEFAULT_VERIFIERS: tuple[str, ...] = (SHIPPED_VERIFIER, str(_SOURCE_TREE / SHIPPED_VERIFIER))


def _first_checkpoint(candidates: tuple[str, ...]) -> str | None:
    from .model import POLICY_FILE

    for ck in candidates:
        if (Path(ck) / POLICY_FILE).is_file():
            return ck
    return None


def shipped_checkpoint() -> str | None:
    """The first of ``DEFAULT_CHECKPOINTS`` that holds a checkpoint, else None."""
    return _first_checkpoint(DEFAULT_CHECKPOINTS)


def shipped_verifier() -> str | None:
    """The first of ``DEFAULT_VERIFIERS`` that holds a checkpoint, else None."""
    return _first_checkpoint(DEFAULT_VERIFIERS)

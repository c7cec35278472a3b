"""The trained checkpoint ``panovln eval`` uses when no policy is chosen: the tiny CPU navigator of the
source tree (``checkpoints/tiny-synthetic-depth``, ``commands/train_navigator.sh``; it reads the
simulator's depth, so it is for simulators, not robots), looked up relative to the working directory,
then next to this source tree (editable installs). ``checkpoints/tiny-synthetic`` (RGB only,
``commands/train_tiny.sh``) is the small policy the robot server tests and benchmarks serve."""

from __future__ import annotations

from pathlib import Path

SHIPPED_CHECKPOINT = "checkpoints/tiny-synthetic-depth"
DEFAULT_CHECKPOINTS: tuple[str, ...] = (SHIPPED_CHECKPOINT,
                                        str(Path(__file__).resolve().parents[3] / SHIPPED_CHECKPOINT))


def shipped_checkpoint() -> str | None:
    """The first of ``DEFAULT_CHECKPOINTS`` that holds a checkpoint, else None."""
    from .model import POLICY_FILE

    for ck in DEFAULT_CHECKPOINTS:
        if (Path(ck) / POLICY_FILE).is_file():
            return ck
    return None

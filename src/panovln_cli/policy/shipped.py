"""The trained checkpoint ``panovln eval`` uses when no policy is chosen: the tiny CPU policy of the
source tree (``commands/train_tiny.sh``), looked up relative to the working directory, then next to
this source tree (editable installs)."""

from __future__ import annotations

from pathlib import Path

SHIPPED_CHECKPOINT = "checkpoints/tiny-synthetic"
DEFAULT_CHECKPOINTS: tuple[str, ...] = (SHIPPED_CHECKPOINT,
                                        str(Path(__file__).resolve().parents[3] / SHIPPED_CHECKPOINT))


def shipped_checkpoint() -> str | None:
    """The first of ``DEFAULT_CHECKPOINTS`` that holds a checkpoint, else None."""
    from .model import POLICY_FILE

    for ck in DEFAULT_CHECKPOINTS:
        if (Path(ck) / POLICY_FILE).is_file():
            return ck
    return None

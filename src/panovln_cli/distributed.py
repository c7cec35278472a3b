"""Which process of a job this is: rank, world size and local rank from the launcher's environment.

One reader of the launchers' variables for evaluation and training:

* torchrun: ``RANK`` / ``WORLD_SIZE`` / ``LOCAL_RANK``;
* SLURM (``srun`` without torchrun): ``SLURM_PROCID`` / ``SLURM_NTASKS`` / ``SLURM_LOCALID``;
* otherwise a single process (rank 0 of 1).

torchrun wins when both are set (``srun torchrun ...``: SLURM's variables describe the per-node
launcher, torchrun's the worker). No torch import: the CLI asks this before anything heavy.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .errors import ConfigError

#: launcher -> (rank, world size, local rank) variables
LAUNCHERS: dict[str, tuple[str, str, str]] = {
    "torchrun": ("RANK", "WORLD_SIZE", "LOCAL_RANK"),
    "slurm": ("SLURM_PROCID", "SLURM_NTASKS", "SLURM_LOCALID"),
}
#: every variable :func:`world` reads (a parent drops them for local child processes)
WORLD_VARS: tuple[str, ...] = tuple(v for names in LAUNCHERS.values() for v in names)


@dataclass(frozen=True)
class World:
    rank: int = 0
    size: int = 1
    local_rank: int = 0
    launcher: str = "local"  # "torchrun", "slurm" or "local"

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def _int(env: Mapping[str, str], key: str, default: int | None = None) -> int:
    raw = env.get(key)
    if raw is None:
        assert default is not None
        return default
    try:
        return int(raw)
    except ValueError:
        raise ConfigError(f"{key}={raw!r} is not an integer", where="environment",
                          fix="unset it, or start the job through torchrun / srun") from None


def world(environ: Mapping[str, str] | None = None, *,
          launchers: Sequence[str] = ("torchrun", "slurm")) -> World:
    """This process's place in the job. A launcher counts when its rank and world-size variables are
    both set; ``launchers`` picks which are honoured, in order (training: torchrun only, its process
    group rendezvous needs torchrun's variables). Raises :class:`ConfigError` on non-integers or a
    rank outside the world."""
    env = os.environ if environ is None else environ
    for name in launchers:
        rk, wk, lk = LAUNCHERS[name]
        if rk in env and wk in env:
            rank, size, local = _int(env, rk), _int(env, wk), _int(env, lk, 0)
            if size < 1 or not 0 <= rank < size:
                raise ConfigError(f"rank {rank} is outside a world of {size}", where="environment")
            return World(rank, size, local, name)
    return World()


def under_torchrun(environ: Mapping[str, str] | None = None) -> bool:
    """True inside a torchrun worker (it sets ``LOCAL_RANK`` and ``WORLD_SIZE``)."""
    env = os.environ if environ is None else environ
    return "LOCAL_RANK" in env and "WORLD_SIZE" in env

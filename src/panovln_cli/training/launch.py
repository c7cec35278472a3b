"""``panovln train --nproc-per-node N …`` re-launches itself under ``torch.distributed.run``.

The child command is ``python -m torch.distributed.run <launcher args> -m panovln_cli train
<the same train args without the launcher flags>``, so plain ``torchrun -m panovln_cli train …``
is the same code path. Single-node runs use ``--standalone`` unless a rendezvous endpoint is
given; multi-node runs need ``--nnodes``, ``--node-rank`` and ``--rdzv-endpoint`` (SLURM:
``commands/train_slurm.sh``).
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass

from ..distributed import under_torchrun
from ..errors import ConfigError


@dataclass
class LaunchSpec:
    nproc_per_node: int
    nnodes: int = 1
    node_rank: int = 0
    rdzv_endpoint: str | None = None
    rdzv_id: str = "panovln"
    max_restarts: int = 0

    def validate(self) -> None:
        if self.nproc_per_node < 1:
            raise ConfigError("--nproc-per-node must be >= 1", where="--nproc-per-node", fix="e.g. 8")
        if self.nnodes < 1 or not 0 <= self.node_rank < self.nnodes:
            raise ConfigError(f"--node-rank {self.node_rank} is outside 0..{self.nnodes - 1}",
                              where="--node-rank", fix="give each node a distinct rank below --nnodes")
        if self.nnodes > 1 and not self.rdzv_endpoint:
            raise ConfigError("multi-node training needs a rendezvous endpoint", where="--rdzv-endpoint",
                              fix="pass --rdzv-endpoint HOST:PORT (the first node's address)")


def torchrun_command(spec: LaunchSpec, train_args: list[str]) -> list[str]:
    """The full command line of the re-launch (for logging and tests)."""
    spec.validate()
    cmd = [sys.executable, "-m", "torch.distributed.run", f"--nproc-per-node={spec.nproc_per_node}"]
    if spec.nnodes == 1 and not spec.rdzv_endpoint:
        cmd.append("--standalone")
    else:
        cmd += [f"--nnodes={spec.nnodes}", f"--node-rank={spec.node_rank}", "--rdzv-backend=c10d",
                f"--rdzv-endpoint={spec.rdzv_endpoint}", f"--rdzv-id={spec.rdzv_id}"]
    cmd += [f"--max-restarts={spec.max_restarts}", "-m", "panovln_cli", "train", *train_args]
    return cmd


def needs_launch(spec: LaunchSpec | None) -> bool:
    """True when the caller asked for processes and we are not already a torchrun worker."""
    return spec is not None and not under_torchrun() and (spec.nproc_per_node > 1 or spec.nnodes > 1)


def launch(spec: LaunchSpec, train_args: list[str], env: dict[str, str] | None = None) -> int:
    """Run the torchrun child and return its exit code."""
    cmd = torchrun_command(spec, train_args)
    full_env = dict(os.environ if env is None else env)
    full_env.setdefault("OMP_NUM_THREADS", "1")
    return subprocess.call(cmd, env=full_env)

"""torch.distributed plumbing: init from torchrun's environment, wrapping, deterministic sharding.

* :func:`init_distributed` reads ``RANK`` / ``WORLD_SIZE`` / ``LOCAL_RANK`` (set by torchrun, through
  :func:`panovln_cli.distributed.world`) and
  initialises the process group — ``nccl`` on CUDA, ``gloo`` on CPU. A plain single process gets
  world size 1 and no process group.
* :func:`wrap_model` applies DDP (default) or FSDP (for the 4B model).
* :func:`shard_indices` is DistributedSampler's rule without the class: a seeded permutation per
  epoch, padded to a multiple of the world size, rank ``r`` takes every ``world``-th index.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

from ..distributed import world

log = logging.getLogger(__name__)


@dataclass
class DistInfo:
    rank: int = 0
    world_size: int = 1
    local_rank: int = 0
    device: str = "cpu"
    backend: str | None = None

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    @property
    def enabled(self) -> bool:
        return self.world_size > 1


TRAIN_LAUNCHERS = ("torchrun",)  # the process group's env:// rendezvous needs torchrun's variables


def env_world() -> tuple[int, int, int]:
    """(rank, world_size, local_rank) from torchrun's variables (0, 1, 0 when absent)."""
    w = world(launchers=TRAIN_LAUNCHERS)
    return w.rank, w.size, w.local_rank


def resolve_device(requested: str = "auto", local_rank: int = 0) -> str:
    import torch

    if requested in ("auto", "cuda") and torch.cuda.is_available():
        return f"cuda:{local_rank}"
    if requested.startswith("cuda") and not torch.cuda.is_available():
        from ..errors import ConfigError

        raise ConfigError(f"device '{requested}' requested but CUDA is not available",
                          where="policy.device", fix="use --set policy.device=cpu (or auto)")
    return "cpu" if requested in ("auto", "cuda") else requested


def init_distributed(device: str = "auto") -> DistInfo:
    import torch
    import torch.distributed as dist

    rank, world, local = env_world()
    dev = resolve_device(device, local)
    if dev.startswith("cuda"):
        torch.cuda.set_device(torch.device(dev))
    if world <= 1:
        return DistInfo(rank=0, world_size=1, local_rank=0, device=dev)
    backend = "nccl" if dev.startswith("cuda") else "gloo"
    if not dist.is_initialized():
        kw: dict[str, Any] = {"backend": backend}
        if backend == "nccl":
            kw["device_id"] = torch.device(dev)
        dist.init_process_group(**kw)
    log.info("distributed: rank %d/%d local %d backend %s device %s", rank, world, local, backend, dev)
    return DistInfo(rank=rank, world_size=world, local_rank=local, device=dev, backend=backend)


def barrier(info: DistInfo) -> None:
    if info.enabled:
        import torch.distributed as dist

        if info.backend == "nccl":
            import torch

            dist.barrier(device_ids=[torch.device(info.device).index or 0])
        else:
            dist.barrier()


def shutdown(info: DistInfo) -> None:
    if info.enabled:
        import torch.distributed as dist

        if dist.is_initialized():
            dist.destroy_process_group()


def broadcast_object(obj: Any, info: DistInfo) -> Any:
    """Rank 0's ``obj`` on every rank."""
    if not info.enabled:
        return obj
    import torch.distributed as dist

    box = [obj]
    dist.broadcast_object_list(box, src=0)
    return box[0]


def all_reduce_mean(value: float, info: DistInfo) -> float:
    if not info.enabled:
        return float(value)
    import torch
    import torch.distributed as dist

    t = torch.tensor([float(value)], dtype=torch.float64,
                     device=info.device if info.backend == "nccl" else "cpu")
    dist.all_reduce(t)
    return float(t.item()) / info.world_size


def wrap_model(model: Any, info: DistInfo, strategy: str = "ddp", *, mixed_precision: Any = None) -> Any:
    """DDP (or FSDP) around ``model`` when running distributed; the model itself otherwise."""
    if not info.enabled:
        return model
    import torch

    if strategy == "fsdp":
        from functools import partial

        from torch.distributed.fsdp import FullyShardedDataParallel as FSDP
        from torch.distributed.fsdp import MixedPrecision
        from torch.distributed.fsdp.wrap import size_based_auto_wrap_policy

        mp = None
        if mixed_precision is not None:
            mp = MixedPrecision(param_dtype=mixed_precision, reduce_dtype=mixed_precision,
                                buffer_dtype=mixed_precision)
        dev = torch.device(info.device)
        return FSDP(model, auto_wrap_policy=partial(size_based_auto_wrap_policy, min_num_params=int(2e7)),
                    mixed_precision=mp, use_orig_params=True,
                    device_id=dev if dev.type == "cuda" else None)
    from torch.nn.parallel import DistributedDataParallel as DDP

    if info.device.startswith("cuda"):
        idx = torch.device(info.device).index
        return DDP(model, device_ids=[idx], output_device=idx, find_unused_parameters=False)
    return DDP(model, find_unused_parameters=False)


def unwrap(model: Any) -> Any:
    return getattr(model, "module", model)


def shard_indices(n: int, *, epoch: int, seed: int, rank: int = 0, world_size: int = 1,
                  shuffle: bool = True) -> list[int]:
    """This rank's indices for ``epoch``: DistributedSampler semantics (padding by wrap-around)."""
    import torch

    if n <= 0:
        return []
    if shuffle:
        g = torch.Generator()
        g.manual_seed(int(seed) + int(epoch))
        order = torch.randperm(n, generator=g).tolist()
    else:
        order = list(range(n))
    total = -(-n // world_size) * world_size
    order = order + order[: total - n] if total > n else order
    while len(order) < total:  # n < world_size - 1: keep wrapping
        order = order + order[: total - len(order)]
    return order[rank:total:world_size]

"""Data preparation on several cores: the frame-cache renders and the recovery roll-outs of one rank
run in a pool of spawned processes (``train.prep_workers``), each keeping its own simulator open
across the chunks it is given. Chunks are independent (every frame is a file, every roll-out is
seeded by its episode), so the output does not depend on the number of workers.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

from ..parent_watch import exit_with_parent

_SIMS: Any = None  # this worker's SimulatorPerScenesDir (set by the pool initializer)


def default_prep_workers(configured: int | None, world_size: int) -> int:
    """``train.prep_workers``, or by default min(2, cores) for a single process and 1 per rank
    under torchrun (the ranks already share the node's cores)."""
    if configured is not None:
        return max(1, int(configured))
    if world_size > 1:
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    return max(1, min(2, cores))


def _init_worker(sim_cfg: Any, parent: int | None = None) -> None:
    global _SIMS
    import atexit

    if parent is not None:
        exit_with_parent(parent)

    from ..sim.base import SimulatorPerScenesDir

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if getattr(sim_cfg, "threads", 1) is None:  # the workers already use the cores: one ray-casting thread each
        sim_cfg = sim_cfg.model_copy(update={"threads": 1})
    _SIMS = SimulatorPerScenesDir(sim_cfg)
    atexit.register(_SIMS.close)


def worker_sims() -> Any:
    """The simulators of the current pool worker."""
    if _SIMS is None:
        raise RuntimeError("worker_sims() is only available inside a prep_pool worker")
    return _SIMS


def chunked(items: Sequence[Any], weights: Sequence[int], target: int) -> list[list[Any]]:
    """Consecutive runs of ``items`` whose ``weights`` add up to about ``target`` each (order kept)."""
    chunks: list[list[Any]] = []
    cur: list[Any] = []
    acc = 0
    for it, w in zip(items, weights):
        cur.append(it)
        acc += int(w)
        if acc >= target:
            chunks.append(cur)
            cur, acc = [], 0
    if cur:
        chunks.append(cur)
    return chunks


def run_chunks(fn: Callable[..., Any], args: Sequence[tuple], workers: int, sim_cfg: Any,
               on_done: Callable[[int, Any], None]) -> None:
    """``fn(*args[i])`` for every chunk in a pool of ``workers`` spawned processes; ``on_done(i, result)``
    is called in this process as each chunk finishes (in completion order)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_init_worker,
                             initargs=(sim_cfg, os.getpid())) as pool:
        futs = {pool.submit(fn, *a): i for i, a in enumerate(args)}
        for fut in as_completed(futs):
            on_done(futs[fut], fut.result())

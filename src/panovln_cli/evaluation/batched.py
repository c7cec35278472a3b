"""Batched evaluation (``eval.batch`` / ``panovln eval --batch K``): K episodes advance in one process.

Every round, each running episode's next policy input is prepared (its current frame rendered in its
own scene and pose), the calls are planned in **one** batched policy call (``plan_batch``: one
padded prefill and one decoding forward per position for all K), and each episode executes the
prefix its execution strategy picks (CGE keyed by (episode, call), as unbatched). A finished episode
is written at once and its slot takes the next pending episode, so K stay in flight.

Records are those of the unbatched run: an episode's trace depends only on its own plans, and a
batched plan equals the plan of the same input alone (same actions, q within float tolerance).
Episodes run in scene order (a stable sort), so the K in flight share a scene and the simulator
rarely switches scenes; records are merged in episode order by the run directory anyway.

Policies without ``plan_batch`` (the reference policies: the oracle rolls out on the shared
simulator, ``random`` counts calls per episode) run one episode at a time, as with ``batch = 1``.

Rendering the K observations in a thread pool was measured not to help on the embedded simulator:
one ERP render already splits its rays over all cores (``sim.threads``), so a pool only interleaves
them (``benchmarks/bench_eval.py --batch``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from .runner import EpisodeRunner, EpisodeState


def supports_batching(policy: Any) -> bool:
    return callable(getattr(policy, "plan_batch", None))


def run_batched(runner: EpisodeRunner, episodes: Sequence[Any], write: Callable[[dict], None],
                progress: Callable[[dict], None] | None = None, batch: int = 8) -> int:
    """Run ``episodes`` with up to ``batch`` in flight; each record goes to ``write`` when it is done."""
    if batch < 1:
        raise ValueError(f"batch must be >= 1, got {batch}")
    policy = runner.policy
    if batch == 1 or not supports_batching(policy):
        from .runner import run_episodes

        return run_episodes(runner, episodes, write, progress, batch=1)
    pending = iter(sorted(episodes, key=lambda ep: str(ep.scene_id)))  # stable: file order within a scene
    active: list[EpisodeState] = []
    n = 0
    exhausted = False
    while True:
        while not exhausted and len(active) < batch:
            ep = next(pending, None)
            if ep is None:
                exhausted = True
                break
            active.append(runner.start(ep))
        if not active:
            return n
        inputs = [runner.policy_input(es) for es in active]
        t0 = time.perf_counter()
        plans = policy.plan_batch(inputs)
        wall = time.perf_counter() - t0
        if len(plans) != len(inputs):
            raise RuntimeError(f"{type(policy).__name__}.plan_batch returned {len(plans)} plans for "
                               f"{len(inputs)} inputs")
        still: list[EpisodeState] = []
        for es, plan in zip(active, plans):
            runner.advance(es, plan, plan.latency_s if plan.latency_s > 0 else wall)
            if runner.done(es):
                rec = runner.finish(es)
                write(rec)
                n += 1
                if progress is not None:
                    progress(rec)
            else:
                still.append(es)
        active = still

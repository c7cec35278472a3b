"""Evaluation throughput: the oracle policy with CGE on the synthetic val_unseen split.

Prints episodes/s and steps/s for
  * on demand, policy that does not look (the oracle: nothing is rendered),
  * on demand, the current ERP rendered at every replan (an oracle that "looks", like a VLM),
  * eager: the ERP rendered after every step (habitat-lab style),
and the speed-up of ``--workers 2`` over 1 (processes, episodes sharded by scene).

With ``--policy-batch K`` it measures batched evaluation instead (issue 15): episodes/s of the shipped
tiny policy (``--checkpoint``, default ``checkpoints/tiny-synthetic``, which never stops) with CGE on
the synthetic val_unseen split at ``eval.batch`` 1 and each K, for each ``--workers`` count,
interleaved ``--repeat`` times, the medians and their ratios over the single-episode runner (batch 1,
one worker), whether every setting wrote the same actions as that runner, and the
``forward`` policy (no model, never stops) as the simulator-only ceiling.

    python benchmarks/bench_eval.py [--episodes N] [--height H] [--skip-workers]
    python benchmarks/bench_eval.py --policy-batch 2,4,8,16 [--workers 1,2] [--episodes 16] [--repeat 2]
        [--skip-forward] [--checkpoint checkpoints/tiny-synthetic-depth]

The numbers depend on the machine's load; the load average is printed with them.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path


def _run(loaded, out: Path):
    from panovln_cli.evaluation.evaluate import evaluate

    if out.exists():
        shutil.rmtree(out)
    t0 = time.perf_counter()
    res = evaluate(loaded, out)
    dt = time.perf_counter() - t0
    from panovln_cli.rundir import read_records

    recs = list(read_records(out).values())
    steps = sum(len(r["actions"]) for r in recs)
    renders = sum(int(r.get("renders", 0)) for r in recs)
    return dt, len(recs), steps, renders, res.summary


def _batches(spec: str, flag: str = "--policy-batch") -> list[int]:
    try:
        ks = sorted({int(x) for x in str(spec).split(",") if x.strip()})
    except ValueError:
        ks = []
    if not ks or ks[0] < 1:
        raise SystemExit(f"{flag}: expected N or a comma list of integers >= 1, got {spec!r}")
    return ks


def _register_looking_oracle() -> None:
    from panovln_cli.policy.base import POLICIES, register_policy

    class LookingOracle(POLICIES.factory("oracle")):
        """The oracle, but its observation is rendered at every replan, as for a VLM: no model cost."""

        name = "oracle-looking"
        needs_observation = True

    register_policy("oracle-looking", LookingOracle)


def policy_batch(args) -> int:
    """episodes/s and steps/s of the tiny policy at eval.batch 1 and each K (medians over interleaved
    repeats), for each ``--workers`` count, against the single-episode runner (batch 1, one worker: the
    runner before batching); beside two rows without a model on the same episodes: ``forward`` (never
    stops, nothing rendered: the simulator's stepping cost) and ``oracle-looking`` (the current ERP and
    history rendered at every replan like the VLM's: what batching the model cannot remove)."""
    import statistics

    from panovln_cli.config import load_config
    from panovln_cli.rundir import read_records

    _register_looking_oracle()
    sizes = sorted({1, *_batches(args.policy_batch)})
    workers = _batches(args.workers, "--workers")
    common = ["cge.strategy=cge", "eval.fsync=false", f"bench.episodes={args.episodes or 8}"]
    if args.data:
        common.append(f"bench.synthetic_dir={args.data}")
    common += args.set
    base = ["policy.name=panovln", f"policy.checkpoint={args.checkpoint}", *common]
    tmp = Path(tempfile.mkdtemp(prefix="bench-eval-batch-"))
    print(f"cores: {os.cpu_count()}  load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    _run(load_config("base/cpu", base + ["bench.episodes=1", "eval.batch=1", "eval.workers=1"]), tmp / "warm")
    rows: dict[str, list[tuple[float, float]]] = {}  # label -> [(episodes/s, steps/s)]
    actions: dict[str, dict] = {}
    settings = [(1, 1)] + [(b, w) for w in workers for b in sizes if (b, w) != (1, 1)]
    # the looking oracle is registered in this process only, so it runs here (eval.workers=1), not in workers
    plain = [] if args.skip_forward else [("forward", ["policy.name=forward"]),
                                           ("oracle-looking", ["policy.name=oracle-looking", "eval.workers=1"])]
    for r in range(max(1, args.repeat)):
        for b, w in settings:
            label = f"batch {b:2d}, {w} worker{'s' if w > 1 else ''}"
            out = tmp / f"b{b}-w{w}-{r}"
            dt, n, steps, renders, s = _run(load_config("base/cpu", base + [f"eval.batch={b}", f"eval.workers={w}"]),
                                            out)
            recs = read_records(out)
            calls = sum(len(x["plans"]) for x in recs.values())
            actions[label] = {i: x["actions"] for i, x in recs.items()}
            rows.setdefault(label, []).append((n / dt, steps / dt))
            print(f"{label} (repeat {r}): {n} ep, {steps} steps, {calls} calls, {renders} renders in {dt:7.2f} s"
                  f"  {n / dt:.3f} ep/s  {steps / dt:6.1f} steps/s  {calls / dt:6.1f} calls/s  SR {s.SR:.1f}", flush=True)
        for label, extra in plain:
            dt, n, steps, renders, s = _run(load_config("base/cpu", common + extra), tmp / f"{label}-{r}")
            rows.setdefault(label, []).append((n / dt, steps / dt))
            print(f"{label} (no model) (repeat {r}): {n} ep, {steps} steps, {renders} renders in {dt:7.2f} s"
                  f"  {n / dt:.3f} ep/s  {steps / dt:6.1f} steps/s", flush=True)
    med = {k: (statistics.median(x[0] for x in v), statistics.median(x[1] for x in v)) for k, v in rows.items()}
    first = next(iter(actions))
    e1 = med[first][0]
    print(f"\nmedians (speed-up in episodes/s over the single-episode runner, {first.strip()}):")
    for label in actions:
        e, st = med[label]
        print(f"  {label}: {e:.3f} ep/s  {st:7.1f} steps/s  {e / e1:5.2f}x  same actions as the single-episode "
              f"runner: {actions[label] == actions[first]}")
    for label, _ in plain:
        e, st = med[label]
        print(f"  {label:14s} {e:.3f} ep/s  {st:7.1f} steps/s  (no model{', one process' if label == 'oracle-looking' else ''})")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  (shared machine: noisy timings)")
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=None, help="first N val_unseen episodes (default: all)")
    ap.add_argument("--height", type=int, default=240, help="ERP height rendered (width 2x)")
    ap.add_argument("--data", default=None, help="synthetic benchmark folder (default: bench.synthetic_dir)")
    ap.add_argument("--skip-workers", action="store_true")
    ap.add_argument("--policy-batch", default=None, metavar="K[,K...]",
                    help="episodes/s of the tiny PanoVLN checkpoint at eval.batch 1 and each K (e.g. 2,4,8,16)")
    ap.add_argument("--skip-forward", action="store_true", help="--policy-batch: skip the rows without a model")
    ap.add_argument("--checkpoint", default="checkpoints/tiny-synthetic")
    ap.add_argument("--repeat", type=int, default=1, help="interleaved repetitions (--policy-batch)")
    ap.add_argument("--workers", default="1", metavar="W[,W...]",
                    help="--policy-batch: eval.workers of the batched rows (e.g. 1,2; base/cpu runs 2: the "
                         "episodes are split over two processes, each with up to K in flight); the baseline "
                         "is always batch 1 with one worker")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="--policy-batch: config override for every row")
    args = ap.parse_args(argv)
    if args.policy_batch is not None:
        return policy_batch(args)

    from panovln_cli.config import load_config

    _register_looking_oracle()
    base = ["policy.name=oracle", "cge.strategy=cge", f"sim.erp_height={args.height}"]
    if args.episodes:
        base.append(f"bench.episodes={args.episodes}")
    if args.data:
        base.append(f"bench.synthetic_dir={args.data}")
    tmp = Path(tempfile.mkdtemp(prefix="bench-eval-"))
    print(f"cores: {os.cpu_count()}  load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    # warm-up: builds the benchmark if needed, loads scenes / geodesic fields once
    _run(load_config("base/cpu", base + ["bench.episodes=1"]), tmp / "warm")
    rows = []
    for label, extra in (("on demand, oracle (no frames)", []),
                         ("on demand, frame at each replan", ["policy.name=oracle-looking"]),
                         ("eager, frame after every step", ["eval.render_on_demand=false"])):
        dt, n, steps, renders, s = _run(load_config("base/cpu", base + extra), tmp / label.split(",")[0].replace(" ", "-"))
        rows.append((label, n, steps, renders, dt, s))
        print(f"{label:34s} {n:4d} ep {steps:6d} steps {renders:6d} renders {dt:7.2f} s  "
              f"{n / dt:6.2f} ep/s {steps / dt:8.1f} steps/s  SR {s.SR:.1f} SPL {s.SPL:.1f}", flush=True)
    if not args.skip_workers:
        import resource

        def cpu() -> float:
            a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
            return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime

        times = {}
        for w in (1, 2):
            c0 = cpu()
            dt, n, steps, _, s = _run(load_config("base/cpu", base + ["eval.render_on_demand=false",
                                                                     f"eval.workers={w}"]), tmp / f"workers-{w}")
            times[w] = dt
            print(f"eager rendering, --workers {w}: {n} ep in {dt:.2f} s ({n / dt:.2f} ep/s, {steps / dt:.1f} steps/s)"
                  f", {cpu() - c0:.1f} CPU-s in all processes  SR {s.SR:.1f}", flush=True)
        print(f"speed-up of --workers 2 over 1: {times[1] / times[2]:.2f}x (target >= 1.7x on 2 free cores)")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

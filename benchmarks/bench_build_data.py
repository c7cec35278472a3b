"""Decision-centric build-data throughput: routes kept per minute per worker, and --workers 2 vs 1.

    python benchmarks/bench_build_data.py [--scenes 4] [--routes 5]

Both runs build the same procedural houses from scratch (fresh output folders) in the same
process session, so the ratio compares like with like. Prints the figures; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from panovln_cli.config import load_config
from panovln_cli.datagen.dataset import build_dataset


def run(workers: int, scenes: int, routes: int, root: Path) -> tuple[float, dict]:
    cfg = load_config("base/cpu", [f"data.scenes={scenes}", f"data.routes_per_scene={routes}",
                                   f"data.workers={workers}", "data.baseline_routes_per_scene=10"]).config
    t0 = time.perf_counter()
    rep = build_dataset(cfg, root / f"w{workers}")
    return time.perf_counter() - t0, rep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenes", type=int, default=4)
    ap.add_argument("--routes", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t1, r1 = run(1, args.scenes, args.routes, root)
        t2, r2 = run(2, args.scenes, args.routes, root)
    per_min_1 = 60.0 * r1["kept"] / t1
    per_min_2 = 60.0 * r2["kept"] / t2
    out = {
        "scenes": args.scenes, "routes_per_scene": args.routes, "kept": r1["kept"],
        "seconds_1_worker": round(t1, 2), "seconds_2_workers": round(t2, 2),
        "routes_per_min_per_worker": round(per_min_1, 2),
        "routes_per_min_2_workers": round(per_min_2, 2),
        "speedup_2_over_1": round(t1 / t2, 3),
        "branching_per_10m": r1["branching_per_10m"], "baseline_branching_per_10m": r1["baseline_branching_per_10m"],
        "branching_ratio_vs_random": r1["branching_ratio_vs_random"],
        "identical_results": r1["kept"] == r2["kept"] and r1["branching_per_10m"] == r2["branching_per_10m"],
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

"""Success by route length: SR / OS / stop rate per geodesic-distance bin of eval runs (issue 14 diagnostics).

    python benchmarks/sr_by_length.py RUN... [--bins 0,5,8,12,100]

Reads RUN/episodes.jsonl (the start's geodesic distance is the first entry of ``geodesic_to_goal``)
and prints, per run and bin, the episode count, SR and OS with 95% bootstrap intervals, the stop rate,
and for failed stops the median path length over the geodesic (how far the agent went before
stopping in the wrong place). Numbers, never assertions.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from panovln_cli.metrics.behaviour import bootstrap_interval
from panovln_cli.rundir import read_records


def start_geodesic(rec: dict) -> float:
    g = rec["geodesic_to_goal"]
    g = json.loads(g) if isinstance(g, str) else g
    return float(g[0])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--bins", default="0,5,8,12,100", help="bin edges in metres")
    a = ap.parse_args()
    edges = [float(x) for x in a.bins.split(",")]
    for run in a.runs:
        recs = list(read_records(run).values())
        g = np.array([start_geodesic(r) for r in recs])
        sr = np.array([float(bool(r["success"])) for r in recs])
        os_ = np.array([float(bool(r["os"])) for r in recs])
        stop = np.array([bool(r["stop_called"]) for r in recs])
        ratio = np.array([float(r["path_length"]) / max(gg, 1e-6) for r, gg in zip(recs, g)])
        print(f"{run}: {len(recs)} episodes")
        print(f"  {'geodesic m':>12} {'n':>4} {'SR [95% CI]':>20} {'OS [95% CI]':>20} {'stop %':>7} {'failed-stop PL/geo':>19}")
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = (g >= lo) & (g < hi)
            if not m.any():
                continue
            s_lo, s_hi = bootstrap_interval(100 * sr[m])
            o_lo, o_hi = bootstrap_interval(100 * os_[m])
            fs = m & stop & (sr == 0)
            pl = f"{np.median(ratio[fs]):.2f}" if fs.any() else "-"
            print(f"  {f'{lo:g}-{hi:g}':>12} {int(m.sum()):>4} {f'{100 * sr[m].mean():.1f} [{s_lo:.1f}, {s_hi:.1f}]':>20} "
                  f"{f'{100 * os_[m].mean():.1f} [{o_lo:.1f}, {o_hi:.1f}]':>20} {100 * stop[m].mean():>7.0f} {pl:>19}")


if __name__ == "__main__":
    main()

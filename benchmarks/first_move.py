"""Does the first move follow the instruction? Initial direction and where the agent leaves the route (issue 14).

    python benchmarks/first_move.py RUN... [--away 0.75] [--cone 45] [--off 1.5]

Reads RUN/episodes.jsonl. Per episode:
- **initial direction**: the agent's displacement from the start when it first gets ``--away`` metres
  away, against the reference path's (same rule); "right" when the angle is under ``--cone`` degrees;
- **leaves the route**: the first position more than ``--off`` metres from the reference polyline, and the
  share of the reference covered before it (the furthest point along the reference reached so far).
Both are split by the instruction's first clause (up to the first comma or full stop): a turn-around
("turn back", "U-turn", "turn around"), "left", "right" or anything else. Bootstrap intervals (95%) on
the shares. Comparing a run with the same checkpoint on shuffled instructions
(``benchmarks/probe_instruction.py``) shows whether the first move reads the instruction at all.
Numbers, never assertions.
"""

from __future__ import annotations

import argparse
import re

import numpy as np

from panovln_cli.metrics.behaviour import bootstrap_interval
from panovln_cli.rundir import read_records

KINDS = ("around", "left", "right", "other")


def first_clause_kind(instruction: str) -> str:
    first = re.split(r"[,.;]", instruction, maxsplit=1)[0].lower()
    if re.search(r"turn back|u-turn|turn around|behind you", first):
        return "around"
    if re.search(r"\bleft\b", first):
        return "left"
    if re.search(r"\bright\b", first):
        return "right"
    return "other"


def floor_xz(points) -> np.ndarray:
    return np.asarray(points, dtype=np.float64)[:, [0, 2]]


def direction_away(path: np.ndarray, away: float) -> np.ndarray | None:
    """Displacement from ``path[0]`` at the first point ``away`` metres from it (None: never that far)."""
    d = np.linalg.norm(path - path[0], axis=1)
    idx = np.nonzero(d > away)[0]
    return None if idx.size == 0 else path[idx[0]] - path[0]


def initial_direction_ok(agent: np.ndarray, ref: np.ndarray, away: float, cone_deg: float) -> bool:
    da, dr = direction_away(agent, away), direction_away(ref, away)
    if dr is None:
        dr = ref[-1] - ref[0]
    if da is None or not np.any(dr):
        return False
    cos = float(np.dot(da, dr) / (np.linalg.norm(da) * np.linalg.norm(dr)))
    return cos > np.cos(np.radians(cone_deg))


def project(p: np.ndarray, ref: np.ndarray, cum: np.ndarray) -> tuple[float, float]:
    """(distance to the reference polyline, arc length of the closest point along it)."""
    a, b = ref[:-1], ref[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0, 1)
    closest = a + t[:, None] * ab
    d = np.linalg.norm(closest - p, axis=1)
    i = int(np.argmin(d))
    return float(d[i]), float(cum[i] + t[i] * (cum[i + 1] - cum[i]))


def covered_before_leaving(agent: np.ndarray, ref: np.ndarray, off: float) -> float | None:
    """Share of the reference covered before the agent is first ``off`` metres from it (None: never)."""
    if len(ref) < 2:
        return None
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ref, axis=0), axis=1))])
    best = 0.0
    for p in agent:
        d, along = project(p, ref, cum)
        if d > off:
            return best / max(cum[-1], 1e-9)
        best = max(best, along)
    return None


def share(mask: np.ndarray) -> str:
    if mask.size == 0:
        return "-"
    lo, hi = bootstrap_interval(100 * mask.astype(float))
    return f"{100 * mask.mean():.0f} [{lo:.0f}, {hi:.0f}]"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--away", type=float, default=0.75, help="metres from the start that fix a direction")
    ap.add_argument("--cone", type=float, default=45.0, help="degrees: an initial direction within this is right")
    ap.add_argument("--off", type=float, default=1.5, help="metres from the reference that count as leaving it")
    a = ap.parse_args()
    for run in a.runs:
        recs = list(read_records(run).values())
        kinds = np.array([first_clause_kind(r["instruction"]) for r in recs])
        ok = np.array([initial_direction_ok(floor_xz(r["positions"]), floor_xz(r["reference_locations"]),
                                            a.away, a.cone) for r in recs])
        cov = [covered_before_leaving(floor_xz(r["positions"]), floor_xz(r["reference_locations"]), a.off)
               for r in recs]
        left = np.array([c is not None for c in cov])
        early = np.array([c is not None and c < 0.25 for c in cov])
        sr = np.array([bool(r["success"]) for r in recs])
        print(f"{run}: {len(recs)} episodes, SR {100 * sr.mean():.1f}")
        print(f"  {'first clause':>12} {'n':>4} {'initial direction ok %':>24} {'leaves route %':>16} "
              f"{'leaves in first 25% %':>22}")
        for k in (*KINDS, "all"):
            m = np.ones(len(recs), bool) if k == "all" else kinds == k
            if not m.any():
                continue
            print(f"  {k:>12} {int(m.sum()):>4} {share(ok[m]):>24} {share(left[m]):>16} {share(early[m]):>22}")


if __name__ == "__main__":
    main()

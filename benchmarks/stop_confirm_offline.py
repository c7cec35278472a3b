"""What would ``policy.stop_verifier_confirm`` do? An exact offline sweep over a run's records.

    python benchmarks/stop_confirm_offline.py RUN [--confirm 0.9,0.95,0.98] [--q 0.02,0.05,0.1,0.2]

RUN is an evaluation with the stop verifier whose plans record ``goal_room_p`` (the verifier) and
``stop_q`` (the navigator's q(stop) at the first position; recorded since 2026-12-25). The confirm rule
only *adds* a stop, at the first position of a call, where ``goal_room_p >= confirm`` and ``stop_q >= q``.
Until the first call where it fires, the agent does exactly what it did in RUN, so the outcome of the
rule is known without running it: the episode ends at that call's state (success when its geodesic
distance to the goal is within the success distance; SPL from the path walked so far), or as in RUN when
the rule never fires. Prints SR / SPL per (confirm, q) with 95% bootstrap intervals and the paired
difference against RUN. Numbers, never assertions; select on val_dev, report once elsewhere.
"""

from __future__ import annotations

import argparse

import numpy as np

from panovln_cli.config.sections.eval import SUCCESS_DISTANCE_M
from panovln_cli.metrics.intervals import bootstrap_interval
from panovln_cli.rundir import read_records


def _floats(spec: str) -> list[float]:
    return [float(x) for x in spec.split(",") if x.strip()]


def outcome(rec: dict, confirm: float, q: float, success_m: float = SUCCESS_DISTANCE_M) -> tuple[float, float]:
    """(success, SPL) of ``rec`` had the confirm rule been on."""
    for plan in rec["plans"]:
        if "goal_room_p" not in plan or "stop_q" not in plan:
            raise SystemExit(f"episode {rec['episode_id']}: plans lack goal_room_p / stop_q; rerun the evaluation "
                             "with policy.stop_verifier on and today's code")
        if plan["goal_room_p"] >= confirm and plan["stop_q"] >= q:
            step = int(plan["step"])
            if plan["actions"][0] == "stop":  # it stopped here anyway
                break
            geo = rec["geodesic_to_goal"]
            pos = np.asarray(rec["positions"][: step + 1], dtype=np.float64)
            walked = float(np.linalg.norm(np.diff(pos, axis=0), axis=1).sum()) if step else 0.0
            ok = float(geo[step] <= success_m)
            shortest = float(geo[0])
            return ok, ok * shortest / max(walked, shortest, 1e-9)
    return float(rec["success"]), float(rec["spl"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("--confirm", default="0.9,0.95,0.98,0.99")
    ap.add_argument("--q", default="0.02,0.05,0.1,0.2,0.3")
    args = ap.parse_args()
    recs = list(read_records(args.run).values())
    base_sr = np.array([float(r["success"]) for r in recs])
    base_spl = np.array([float(r["spl"]) for r in recs])
    lo, hi = bootstrap_interval(base_sr * 100)
    print(f"{args.run}: {len(recs)} episodes, SR {base_sr.mean() * 100:.1f} [{lo:.1f}, {hi:.1f}], "
          f"SPL {base_spl.mean() * 100:.1f}")
    print("| confirm | q | SR [95% CI] | SPL | Δ SR vs run [95% CI] | episodes changed |")
    print("|---|---|---|---|---|---|")
    for c in _floats(args.confirm):
        for q in _floats(args.q):
            got = np.array([outcome(r, c, q) for r in recs])
            sr, spl = got[:, 0], got[:, 1]
            lo, hi = bootstrap_interval(sr * 100)
            dlo, dhi = bootstrap_interval((sr - base_sr) * 100)
            changed = int(np.sum(np.abs(spl - base_spl) > 1e-9))
            print(f"| {c:g} | {q:g} | {sr.mean() * 100:.1f} [{lo:.1f}, {hi:.1f}] | {spl.mean() * 100:.1f} | "
                  f"{(sr - base_sr).mean() * 100:+.1f} [{dlo:+.1f}, {dhi:+.1f}] | {changed} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

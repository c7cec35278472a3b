"""Robot trial settings compared on the same episodes: per-setting medians and paired differences (issue 18).

    python benchmarks/realworld_paired.py DIR [--settings sync-cge async-cge sync-fixed-4 async-fixed-4]
        [--pairs sync-cge:sync-fixed-4 sync-cge:async-cge ...]

DIR is ``OUT/realworld-efficiency`` of ``commands/cpu_paper.sh`` (one ``SETTING/EPISODE/TRIAL.jsonl`` per
trial). Prints, per setting, the mean and the median of each trial metric (Time, Speed, Wait, Pauses, Calls,
Latency, plus SR and NE), and for each pair ``A:B`` the paired difference A − B of the means over the
episodes both settings ran, with its 95% bootstrap interval (episodes resampled, 2,000 resamples, seed 0).
The table of the paper averages trials; a trial that runs to ``robot.max_calls`` dominates such a mean,
which is why the medians are printed beside it. Numbers, never assertions.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from panovln_cli.metrics.intervals import bootstrap_interval
from panovln_cli.metrics.realworld import TRIAL_KEYS, load_trial

KEYS = (*TRIAL_KEYS, "SR", "NE")
DIGITS = {"Latency": 3, "NE": 2}  # the rest: 1 decimal


def trials_of(setting_dir: Path) -> dict[str, dict[str, float]]:
    """episode id -> the trial's metrics (SR as 0/100, NE in metres)."""
    out = {}
    for log in sorted(setting_dir.glob("*/TRIAL.jsonl")):
        t = load_trial(log)
        if t.warnings and t.reason is None:
            continue  # cut off: not a trial (the recipes set these aside)
        row = {k: getattr(t, k) for k in TRIAL_KEYS}
        row["SR"] = 100.0 * bool(t.success) if t.success is not None else None
        row["NE"] = t.ne
        out[log.parent.name] = row
    return out


def _values(rows, key):
    return [float(r[key]) for r in rows if r.get(key) is not None and math.isfinite(float(r[key]))]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("dir", type=Path)
    ap.add_argument("--settings", nargs="+", default=["sync-cge", "async-cge", "sync-fixed-4", "async-fixed-4"])
    ap.add_argument("--pairs", nargs="+", default=["sync-cge:sync-fixed-4", "async-cge:async-fixed-4",
                                                   "async-cge:sync-cge", "async-fixed-4:sync-fixed-4"])
    args = ap.parse_args()
    data = {s: trials_of(args.dir / s) for s in args.settings}
    print("| setting | trials | " + " | ".join(f"{k} mean / median" for k in KEYS) + " |")
    print("|---|---:|" + "---:|" * len(KEYS))
    for s, rows in data.items():
        cells = []
        for k in KEYS:
            v = _values(rows.values(), k)
            n = DIGITS.get(k, 1)
            cells.append(f"{np.mean(v):.{n}f} / {np.median(v):.{n}f}" if v else "–")
        print(f"| {s} | {len(rows)} | " + " | ".join(cells) + " |")
    print()
    print("| A − B | episodes | " + " | ".join(f"Δ {k} [95% CI]" for k in KEYS) + " |")
    print("|---|---:|" + "---:|" * len(KEYS))
    for pair in args.pairs:
        a, b = pair.split(":")
        shared = sorted(set(data.get(a, {})) & set(data.get(b, {})))
        cells = []
        for k in KEYS:
            d = [float(data[a][e][k]) - float(data[b][e][k]) for e in shared
                 if data[a][e].get(k) is not None and data[b][e].get(k) is not None]
            if not d:
                cells.append("–")
                continue
            lo, hi = bootstrap_interval(d)
            n = DIGITS.get(k, 1)
            cells.append(f"{np.mean(d):+.{n}f} [{lo:+.{n}f}, {hi:+.{n}f}]")
        print(f"| {a} − {b} | {len(shared)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

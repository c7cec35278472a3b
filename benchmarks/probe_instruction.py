"""Does the navigator follow the instruction? A closed-loop control for issue 14.

    python benchmarks/probe_instruction.py SRC_DIR OUT_DIR [--split val_dev] [--seed 0]

Copies a synthetic benchmark directory (``bench.synthetic_dir``) to OUT_DIR and, in the copy's
SPLIT, gives every episode the instruction of another episode **of the same house** (a seeded
derangement within each house). Starts, goals and reference paths stay; only the text changes. Then

    panovln eval --bench synthetic --split val_dev --set bench.synthetic_dir=OUT_DIR --checkpoint CK --out RUN_SHUF
    panovln metrics RUN RUN_SHUF --paired      # or a paired bootstrap over the shared episodes

The SR drop from the true to the shuffled instructions is what the instruction contributes; a policy
that navigates by the house's layout alone loses nothing. (The open-loop counterpart is the
``instruction`` KL of ``benchmarks/probe_policy.py``.) Prints the number of episodes whose text changed.
"""

from __future__ import annotations

import argparse
import gzip
import json
import random
import shutil
from collections import defaultdict
from pathlib import Path


def derangement(n: int, rng: random.Random) -> list[int]:
    """A permutation of range(n) with no fixed point (n >= 2); identity for n < 2."""
    if n < 2:
        return list(range(n))
    while True:
        p = list(range(n))
        rng.shuffle(p)
        if all(i != j for i, j in enumerate(p)):
            return p


def shuffle_split(path: Path, seed: int) -> int:
    with gzip.open(path, "rt") as f:
        doc = json.load(f)
    by_house: dict[str, list[dict]] = defaultdict(list)
    for ep in doc["episodes"]:
        by_house[ep["scene_id"]].append(ep)
    rng = random.Random(seed)
    changed = 0
    for scene in sorted(by_house):
        eps = by_house[scene]
        texts = [ep["instruction"] for ep in eps]
        for ep, j in zip(eps, derangement(len(eps), rng)):
            changed += texts[j]["instruction_text"] != ep["instruction"]["instruction_text"]
            ep["instruction"] = texts[j]
    tmp = path.with_suffix(".tmp")
    with gzip.open(tmp, "wt") as f:
        json.dump(doc, f)
    tmp.replace(path)
    return changed


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("src", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--split", default="val_dev")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    split = a.src / "episodes" / a.split / f"{a.split}.json.gz"
    if not split.is_file():
        raise SystemExit(f"{split}: no such split file (build the benchmark first, e.g. panovln eval --bench synthetic)")
    if a.out.exists():
        raise SystemExit(f"{a.out} exists; choose a new OUT_DIR")
    shutil.copytree(a.src, a.out)
    n = shuffle_split(a.out / "episodes" / a.split / f"{a.split}.json.gz", a.seed)
    print(f"{a.out}: {n} {a.split} episodes now carry another episode's instruction (same house)")


if __name__ == "__main__":
    main()

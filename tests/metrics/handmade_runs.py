"""Hand-made eval runs whose metrics are known by construction (DESIGN §4.2, §4.3).

Every episode walks 4 m along +x (two positions, 0 and 4 m):

* ``"S"`` success: the goal is 4 m ahead (geodesic 4 → 0) and the agent stops there:
  OS = SR = SPL = 1 (path 4 m = d0), nDTW = SDTW = 1 (the reference is the path);
* ``"F"`` failure: it stops 4 m short of the goal (geodesic 8 → 4): OS = SR = SPL = SDTW = 0, nDTW = 1;
* ``"O"`` oracle only: it reaches the goal but never stops: OS = 1, SR = SPL = SDTW = 0, nDTW = 1.

Lower-case (``"s"``, ``"f"``, ``"o"``) shifts the reference 3 m sideways: DTW = 3 + 3 = 6 over |R| = 2
points, nDTW = exp(−6 / (2 · 3)) = 1/e; ``"-"`` gives an episode without reference locations
(nDTW/SDTW undefined, left out of their means).
"""

from __future__ import annotations

import json
from pathlib import Path

from panovln_cli.metrics.nav import metrics_of_record, summarize

GEO = {"s": [4.0, 0.0], "f": [8.0, 4.0], "o": [4.0, 0.0]}


def record(eid, kind: str = "S", *, scene: str = "synthetic/house_000.glb", instruction: str | None = None) -> dict:
    k = kind.lower()
    k = "f" if k == "-" else k
    pos = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0]]
    ref = [] if kind == "-" else ([[0.0, 0.0, 3.0], [4.0, 0.0, 3.0]] if kind.islower() else pos)
    rec = {"episode_id": str(eid), "scene_id": scene, "trajectory_id": int(eid),
           "instruction": instruction or f"Walk four metres to goal {eid}.", "positions": pos,
           "geodesic_to_goal": GEO[k], "reference_locations": ref, "actions": [1] * 16 + ([0] if k != "o" else []),
           "stop_called": k != "o",
           "plans": [{"step": 0, "actions": ["forward"] * 18, "uncertainty": [0.1] * 18, "executed": 16,
                      "latency_s": 0.01}]}
    m = metrics_of_record(rec)
    rec.update({k2: m[k2] for k2 in ("ne", "os", "success", "spl", "ndtw", "sdtw", "path_length", "steps", "calls")})
    return rec


def make_run(path: Path, kinds: str, *, first_id: int = 1, overrides=(), scene: str = "synthetic/house_000.glb") -> str:
    """A finished run directory with one episode per letter of ``kinds`` (ids from ``first_id``)."""
    from panovln_cli.config import load_config
    from panovln_cli.rundir import prepare_run_dir

    prepare_run_dir(path, load_config(None, list(overrides)), command=["panovln", "eval", "(test)"])
    recs = [record(first_id + i, k, scene=scene) for i, k in enumerate(kinds)]
    with open(path / "episodes.jsonl", "w") as f:
        f.writelines(json.dumps(r) + "\n" for r in recs)
    summary = summarize([metrics_of_record(r) for r in recs], run=str(path)).to_json()
    (path / "summary.json").write_text(json.dumps(summary))
    return str(path)

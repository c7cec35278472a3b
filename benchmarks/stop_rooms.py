"""Where does the policy stop? Wrong stops split by room and object (issue 14's stopping diagnostics).

    python benchmarks/stop_rooms.py RUN... [--bench data/synthetic]

Reads RUN/episodes.jsonl and the house sidecars of the benchmark (BENCH/scenes/SCENE.json: room
rectangles, objects). For every episode that called stop it finds the room of the stop position and of
the goal, and the goal object (the object named in the instruction's last sentence that lies nearest
the goal). It prints, per run, how the stops divide into: success (≤ 3 m); in the goal room but > 3 m;
in another room *of the goal room's type*; in a room of another type (and how often that type is named
in the instruction, i.e. a room the route passes through); and, for the wrong stops, how often an object
with the goal object's label (any colour) or its label and colour lies within 1.5 m of the stop. Shares are of the stopped episodes, with 95% bootstrap intervals. Numbers, never assertions.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np

from panovln_cli.metrics.behaviour import bootstrap_interval
from panovln_cli.rundir import read_records
from panovln_cli.sim.procgen import load_sidecar

NEAR_M = 1.5


def room_of(side: dict, x: float, z: float) -> dict | None:
    for room in side["rooms"]:
        xs = [p[0] for p in room["polygon"]]
        zs = [p[1] for p in room["polygon"]]
        if min(xs) - 1e-3 <= x <= max(xs) + 1e-3 and min(zs) - 1e-3 <= z <= max(zs) + 1e-3:
            return room
    return None


def goal_object(side: dict, instruction: str, goal: list[float]) -> dict | None:
    last = [s for s in re.split(r"[.!?]\s*", instruction.lower()) if s.strip()]
    text = last[-1] if last else ""
    named = [o for o in side["objects"] if o["label"].lower() in text]
    if not named:
        return None
    gx, gz = goal[0], goal[2]
    return min(named, key=lambda o: (o["position"][0] - gx) ** 2 + (o["position"][2] - gz) ** 2)


def near(side: dict, x: float, z: float, label: str, colour: str | None) -> bool:
    for o in side["objects"]:
        if o["label"] != label or (colour is not None and o["colour"] != colour):
            continue
        if np.hypot(o["position"][0] - x, o["position"][2] - z) <= NEAR_M:
            return True
    return False


def classify(rec: dict, side: dict) -> dict:
    x, _, z = rec["positions"][-1]
    goal = rec["goal"]
    at = room_of(side, x, z)
    gr = room_of(side, goal[0], goal[2])
    obj = goal_object(side, rec["instruction"], goal)
    out = {"success": bool(rec["success"]), "goal_room": at is not None and gr is not None and at["id"] == gr["id"],
           "goal_type": at is not None and gr is not None and at["type"] == gr["type"],
           "label_near": None, "label_colour_near": None,
           "type_named": at is not None and at["type"].replace("_", " ").lower() in rec["instruction"].lower()}
    if obj is not None:
        out["label_near"] = near(side, x, z, obj["label"], None)
        out["label_colour_near"] = near(side, x, z, obj["label"], obj["colour"])
    return out


def share(flags: list[bool]) -> str:
    if not flags:
        return "-"
    v = 100 * np.array(flags, dtype=float)
    lo, hi = bootstrap_interval(v)
    return f"{v.mean():.0f} [{lo:.0f}, {hi:.0f}] (n={len(flags)})"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--bench", default="data/synthetic", help="benchmark directory (its scenes/ hold the sidecars)")
    a = ap.parse_args()
    sides: dict[str, dict] = {}
    for run in a.runs:
        recs = [r for r in read_records(run).values() if r.get("stop_called")]
        rows = []
        for r in recs:
            scene = r["scene_id"]
            if scene not in sides:
                sides[scene] = load_sidecar(Path(a.bench) / "scenes" / scene)
            rows.append(classify(r, sides[scene]))
        wrong = [c for c in rows if not c["success"]]
        print(f"{run}: {len(rows)} stopped episodes, {len(wrong)} wrong stops")
        print(f"  success (≤ 3 m)                       {share([c['success'] for c in rows])}")
        print(f"  wrong stop, in the goal room            {share([c['goal_room'] for c in wrong])}")
        print(f"  wrong stop, other room of the goal's type {share([c['goal_type'] and not c['goal_room'] for c in wrong])}")
        print(f"  wrong stop, room of another type        {share([not c['goal_type'] for c in wrong])}")
        other = [c for c in wrong if not c["goal_type"]]
        print(f"  of those, the stop room's type is named in the instruction {share([c['type_named'] for c in other])}")
        lab = [c for c in wrong if c["label_near"] is not None]
        print(f"  wrong stop, goal label within {NEAR_M} m    {share([c['label_near'] for c in lab])}")
        print(f"  wrong stop, goal label+colour within {NEAR_M} m {share([c['label_colour_near'] for c in lab])}")
        ok = [c for c in rows if c["success"] and c["label_near"] is not None]
        print(f"  successful stop, goal label+colour within {NEAR_M} m {share([c['label_colour_near'] for c in ok])}")


if __name__ == "__main__":
    main()

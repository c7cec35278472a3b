"""Replay a 200-step episode to mp4 at 960×480 on CPU (embedded mesh simulator, procedural house).

    /work/venv/bin/python benchmarks/bench_replay.py [--steps 200] [--height 480] [--seed 3] [--out DIR]

Builds a procedural house, walks the shortest-path follower through random waypoints for exactly
``--steps`` actions, writes that as an eval run (DESIGN §4.2 record with plans every 6 actions,
H = 18), then times ``replay_episode(..., video=True)``: the scene load, the four stills and
figures, and the video (one re-rendered panorama + inset + annotation band per position, H.264 via
imageio-ffmpeg). Prints one line per phase and the per-frame costs.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np


def build_run(root: Path, steps: int, seed: int, height: int) -> tuple[Path, str]:
    from panovln_cli.actions import ACTIONS
    from panovln_cli.config import load_config
    from panovln_cli.fileio import dumps
    from panovln_cli.rundir import prepare_run_dir
    from panovln_cli.sim.base import AgentState
    from panovln_cli.sim.follower import follow_waypoints
    from panovln_cli.sim.mesh import MeshSimulator
    from panovln_cli.sim.procgen import generate_house, write_house

    scenes = root / "scenes"
    write_house(generate_house(seed, 120.0, 160.0), scenes, "house")
    loaded = load_config(
        "base/cpu", [f"bench.synthetic_dir={root}", f"sim.erp_height={height}", "policy.name=oracle"]
    )
    sim = MeshSimulator(loaded.config.sim, scenes_dir=str(scenes))
    sim.load_scene("house.glb")
    rng = np.random.default_rng(seed)
    start = sim.sample_navigable_point(rng)
    waypoints = [sim.sample_navigable_point(rng) for _ in range(12)]
    state0 = AgentState.from_heading(start, 0.0)
    actions, _ = follow_waypoints(sim, state0, waypoints, max_steps=steps + 1)
    actions = (actions + [2] * steps)[: steps - 1] + [0]  # exactly `steps` actions, ending with stop
    sim.reset(state0.position, state0.rotation)
    states = [sim.get_state()]
    for a in actions:
        states.append(sim.step(a).state)
    goal = states[-1].position
    geo = [float(sim.geodesic_distance(s.position, goal)) for s in states]
    plans, s = [], 0
    while s < len(actions):
        words = [ACTIONS[a] for a in actions[s : s + 18]] + ["stop"] * max(0, 18 - len(actions[s : s + 18]))
        u = [0.02 + 0.05 * i for i in range(18)]
        plans.append(
            {
                "step": s,
                "actions": words,
                "uncertainty": u,
                "executed": min(6, len(actions) - s),
                "latency_s": 0.1,
            }
        )
        s += 6
    rec = {
        "episode_id": "bench",
        "scene_id": "house.glb",
        "instruction": "benchmark route through the house",
        "positions": [p.position.tolist() for p in states],
        "rotations": [p.rotation.tolist() for p in states],
        "geodesic_to_goal": geo,
        "reference_locations": [p.position.tolist() for p in states[::8]],
        "goal": goal.tolist(),
        "actions": actions,
        "stop_called": True,
        "plans": plans,
        "ne": geo[-1],
        "os": 1,
        "success": 1,
        "spl": 1.0,
        "ndtw": 1.0,
        "sdtw": 1.0,
        "path_length": float(sum(np.linalg.norm(np.diff([p.position for p in states], axis=0), axis=1))),
        "steps": len(actions),
        "calls": len(plans),
    }
    run = prepare_run_dir(root / "run", loaded, command=["bench_replay"])
    (run / "episodes.jsonl").write_text(dumps(rec) + "\n")
    sim.close()
    return run, "bench"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--height", type=int, default=480, help="panorama height (width 2x)")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    from panovln_cli.replay.episode import replay_episode
    from panovln_cli.replay.video import count_frames

    root = Path(args.out or tempfile.mkdtemp(prefix="bench_replay_"))
    t0 = time.perf_counter()
    run, eid = build_run(root, args.steps, args.seed, args.height)
    print(f"setup (house + {args.steps}-step trajectory): {time.perf_counter() - t0:.2f} s")
    t1 = time.perf_counter()
    res = replay_episode(run, eid, root / "replay", video=True, video_erp_height=args.height)
    total = time.perf_counter() - t1
    t = res["timing"]
    n = res["frames"]
    print(
        f"replay to mp4: {total:.2f} s total for {n} frames at {res['frame_size'][0]}x{res['frame_size'][1]} "
        f"(panorama {2 * args.height}x{args.height})"
    )
    for k, v in t.items():
        print(f"  {k:16s} {v:7.2f} s")
    print(f"  video per frame  {1000 * t['video_s'] / n:7.1f} ms (render + inset + band + encode)")
    print(
        f"  frames in file   {count_frames(res['video'])}   size {res['video'].stat().st_size / 1e6:.2f} MB"
    )
    print(f"  output           {res['video']}")
    if not math.isfinite(total):  # pragma: no cover
        raise SystemExit(1)


if __name__ == "__main__":
    main()

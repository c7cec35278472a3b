"""Synchronous vs ``--async`` execution on the simulated robot: Time, Speed, Wait %, Pauses, Calls, SR.

Same policy, same routes, same timing model for both modes:
  * routes: the first N episodes of a small synthetic val_unseen split (built in a temp dir);
  * policy: the oracle bound to each episode (``SimTrackedPolicy``) behind the real HTTP server,
    with an emulated inference time (default 1.08 s, the paper's PanoVLN latency per call);
  * network: ``robot.sim_network_delay_s`` (default 0.272 s, the paper's measured overhead);
  * motion: Go2-like 0.5 m/s forward, 1.0 rad/s turns (0.5 s per 0.25 m, 0.26 s per 15°);
  * strategy: CGE (default) or ``--fixed K``.

    python benchmarks/bench_async.py [--episodes 4] [--latency 1.08] [--delay 0.272] [--fixed K]

Prints per-mode means of the DESIGN §4.4 metrics computed by ``metrics/realworld.py`` from the logs,
plus ``Idle %``: the share of the trial the robot stood still (Wait counts request -> response time
even while the robot keeps moving, so in async mode Wait no longer means standing).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


class EmulatedLatency:
    """Wraps a policy and sleeps so that each call costs ``latency_s`` (like a 4B VLM on a 3090)."""

    def __init__(self, inner, latency_s: float):
        self.inner, self.latency_s = inner, latency_s
        self.name = inner.name
        self.horizon = inner.horizon
        self.needs_observation = True

    def reset(self, episode=None, sim=None):
        self.inner.reset(episode, sim)

    def plan(self, inp):
        t0 = time.perf_counter()
        plan = self.inner.plan(inp)
        time.sleep(max(0.0, self.latency_s - (time.perf_counter() - t0)))
        return plan


def idle_percent(events: list, stationary_intervals) -> float:
    t0 = next(e["t"] for e in events if e["event"] == "start")
    t1 = next(e["t"] for e in reversed(events) if e["event"] == "end")
    segs, since = [], None
    for e in events:
        if e["event"] == "motion_start" and since is None:
            since = e["t"]
        elif e["event"] == "motion_end" and since is not None:
            segs.append((since, e["t"]))
            since = None
    return 100.0 * sum(stationary_intervals(t0, t1, segs)) / (t1 - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--latency", type=float, default=1.08)
    ap.add_argument("--delay", type=float, default=0.272)
    ap.add_argument("--fixed", type=int, default=None)
    ap.add_argument("--synthetic-dir", default=None)
    a = ap.parse_args()

    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "robot"))
    from robot_helpers import LiveServer

    from panovln_cli.bench import load_episodes
    from panovln_cli.config import load_config
    from panovln_cli.fileio import read_jsonl
    from panovln_cli.metrics.realworld import load_trial, mean_of
    from panovln_cli.policy.base import build_policy
    from panovln_cli.robot.client import run_trial
    from panovln_cli.robot.server import create_app
    from panovln_cli.robot.sim_robot import SimRobot
    from panovln_cli.robot.tracked_policy import SimTrackedPolicy
    from panovln_cli.sim.base import build_simulator
    from panovln_cli.trial_log import stationary_intervals

    root = a.synthetic_dir or tempfile.mkdtemp(prefix="bench-async-")
    sets = [f"bench.synthetic_dir={root}", "bench.houses_train=1", "bench.houses_val_unseen=1",
            f"bench.episodes_per_house={max(2, a.episodes)}", "bench.val_seen_per_house=0",
            "robot.sim_forward_speed=0.5", "robot.sim_turn_rate=1.0", f"robot.sim_network_delay_s={a.delay}",
            "robot.request_timeout_s=30", "policy.name=oracle"]
    if a.fixed:
        sets += ["cge.strategy=fixed", f"cge.fixed_k={a.fixed}"]
    cfg = load_config("base/cpu", sets).config
    episodes, scenes_dir = load_episodes(cfg)
    episodes = episodes[: a.episodes]
    out = Path(tempfile.mkdtemp(prefix="bench-async-trials-"))
    results: dict[str, list] = {"sync": [], "async": []}
    idles: dict[str, list[float]] = {"sync": [], "async": []}
    for ep in episodes:
        for mode in ("sync", "async"):
            server_sim = build_simulator(cfg.sim, scenes_dir)
            policy = EmulatedLatency(SimTrackedPolicy(build_policy(cfg), server_sim, ep), a.latency)
            robot_sim = build_simulator(cfg.sim, scenes_dir)
            robot = SimRobot(robot_sim, cfg, ep)
            with LiveServer(create_app(policy, cfg, model_id="oracle+latency")) as srv:
                res = run_trial(robot, cfg, ep.instruction_text, out / f"{ep.episode_id}-{mode}", server_url=srv.url,
                                asynchronous=(mode == "async"), setting="Simulated",
                                judge=lambda r, robot=robot: robot.outcome(r.stop_called))
            server_sim.close()
            robot_sim.close()
            m = load_trial(res.log_path)
            idles[mode].append(idle_percent(list(read_jsonl(res.log_path)), stationary_intervals))
            results[mode].append(m)
            print(f"episode {ep.episode_id} {mode:5s}: {res.reason}, Time {m.Time:6.1f} s, Wait {m.Wait:5.1f} %, "
                  f"Pauses {m.Pauses:3d}, Calls {m.Calls:3d}, success {m.success}, NE {m.ne:.2f} m", flush=True)
    strat = f"fixed-{a.fixed}" if a.fixed else "CGE"
    print(f"\noracle + {strat}, emulated inference {a.latency:g} s, network {a.delay:g} s, "
          f"{len(episodes)} routes, load avg {os.getloadavg()[0]:.1f}")
    print(f"{'mode':6s} {'Time s':>8s} {'Speed cm/s':>11s} {'Wait %':>7s} {'Idle %':>7s} {'Pauses':>7s} "
          f"{'Calls':>6s} {'Latency s':>9s} {'SR %':>6s}")
    for mode, ms in results.items():
        mean = mean_of(ms)
        sr = 100.0 * sum(bool(m.success) for m in ms) / len(ms)
        idle = sum(idles[mode]) / len(ms)
        print(f"{mode:6s} {mean['Time']:8.1f} {mean['Speed']:11.1f} {mean['Wait']:7.1f} {idle:7.1f} "
              f"{mean['Pauses']:7.2f} {mean['Calls']:6.1f} {mean['Latency']:9.2f} {sr:6.1f}")
    print(f"trial logs: {out}")


if __name__ == "__main__":
    main()

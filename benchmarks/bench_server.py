"""The policy server on loopback: per-call overhead, and concurrent clients batched vs unbatched.

overhead: a zero-cost policy (a constant plan) is served by ``create_app`` + uvicorn in a separate
process; the client sends a 960x480 JPEG panorama per call through ``PlanClient`` (multipart, JSON
reply), like the robot does. Reported: the round trip minus the server-side inference time (~0
here), i.e. HTTP + multipart + JPEG decode + session bookkeeping + strategy; median and p95 over N
calls (target: median <= 10 ms). The paper measured 272 ms of network overhead per call over its
robot's Wi-Fi.

concurrent: the shipped tiny PanoVLN policy (checkpoints/tiny-synthetic) served twice in the same
run, with batching (robot.max_batch, default 8) and without (max_batch = 1); ``--clients`` robots
(default 16), each its own session with a growing history, send their calls back to back. Reported
per run: p50/p95 round-trip latency, requests/s and the server's mean batch size; the settings
alternate ``--repeats`` times (the medians are printed last), since the CPU may be shared.

    python benchmarks/bench_server.py [--mode both|overhead|concurrent] [--calls 300] [--width 960]
                                      [--clients 16] [--client-calls 12] [--max-batch 8] [--repeats 2]
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

CHECKPOINT = Path(__file__).resolve().parents[1] / "checkpoints" / "tiny-synthetic"


class ZeroCostPolicy:
    name = "zero-cost"
    horizon = 18
    needs_observation = True

    def reset(self, episode=None, sim=None):
        pass

    def plan(self, inp):
        from panovln_cli.policy.base import one_hot_plan

        return one_hot_plan([1] * 6 + [2] * 6 + [1] * 6, 0.9)


def serve(port: int, policy: str = "zero-cost", max_batch: int | None = None) -> None:
    from panovln_cli.cli.main import quiet_third_party

    quiet_third_party()  # as `panovln serve-robot` does: no transformers "Loading weights" bar in the figures
    from panovln_cli.config import load_config
    from panovln_cli.robot.server import create_app
    from panovln_cli.robot.server import serve as run
    from panovln_cli.robot.service import PlanService

    overrides = [] if max_batch is None else [f"robot.max_batch={max_batch}"]
    if policy == "tiny":
        from panovln_cli.policy.model import PanoVLNPolicy

        pol = PanoVLNPolicy.from_pretrained(str(CHECKPOINT))
        cfg = load_config("base/cpu", overrides).config
    else:
        pol, cfg = ZeroCostPolicy(), load_config(None, overrides).config
    svc = PlanService(pol, cfg)
    # uvicorn re-raises the SIGTERM it caught once it has shut down: a handler that returns lets
    # this process report the batches first
    signal.signal(signal.SIGTERM, lambda *_: None)
    run(create_app(pol, cfg, service=svc), "127.0.0.1", port, log_level="error")
    sizes = [b.size for b in svc.batch_log()]  # after Ctrl-C / SIGTERM: what the batcher formed
    if sizes:
        print(f"BATCHES {len(sizes)} {statistics.mean(sizes):.3f} {max(sizes)}", flush=True)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(port: int, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, __file__, "--serve", str(port), *extra], stdout=subprocess.PIPE,
                            text=True)


def _wait_ready(client, proc: subprocess.Popen, timeout: float = 120) -> None:
    deadline = time.monotonic() + timeout
    while True:
        try:
            client.health()
            return
        except Exception:  # noqa: BLE001 - not up yet
            if time.monotonic() > deadline or proc.poll() is not None:
                raise SystemExit("server did not start") from None
            time.sleep(0.1)


def _stop(proc: subprocess.Popen) -> str:
    proc.terminate()
    try:
        out, _ = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return out or ""


def _panorama(width: int):
    """A natural-looking panorama (smooth gradients + noise) compresses like a camera frame."""
    import numpy as np

    h, w = width // 2, width
    yy, xx = np.mgrid[0:h, 0:w]
    rng = np.random.default_rng(0)
    img = np.stack([(xx * 255 // w), (yy * 255 // h), ((xx + yy) % 256)], -1).astype(np.int16)
    return np.clip(img + rng.normal(0, 12, img.shape), 0, 255).astype(np.uint8)


def overhead(a: argparse.Namespace) -> None:
    from panovln_cli.robot.plan_client import PlanClient
    from panovln_cli.robot.protocol import decode_jpeg, encode_jpeg

    port = _free_port()
    proc = _start(port)
    try:
        client = PlanClient(f"http://127.0.0.1:{port}", timeout_s=10)
        _wait_ready(client, proc, 60)
        img = _panorama(a.width)
        h, w = img.shape[:2]
        t0 = time.perf_counter()
        jpeg = encode_jpeg(img, 90)
        t_enc = time.perf_counter() - t0
        dec = []
        for _ in range(30):
            t0 = time.perf_counter()
            decode_jpeg(jpeg)
            dec.append(time.perf_counter() - t0)
        over, rtt = [], []
        for k in range(a.calls + 10):
            r = client.plan(jpeg, instruction="walk down the hallway and stop at the door", session="bench",
                            reset=(k == 0), step=6 * k)
            if k >= 10:  # warm-up
                rtt.append(r.round_trip_s)
                over.append(r.round_trip_s - r.latency_s)
        client.close()
    finally:
        _stop(proc)
    q = statistics.quantiles(over, n=20)
    print(f"/v1/plan on loopback, {w}x{h} JPEG ({len(jpeg) / 1024:.0f} KiB, client encode {1e3 * t_enc:.1f} ms), "
          f"zero-cost policy, {len(over)} calls, load avg {os.getloadavg()[0]:.1f}")
    print(f"  overhead (round trip - server inference): median {1e3 * statistics.median(over):.2f} ms, "
          f"p95 {1e3 * q[18]:.2f} ms  (target median <= 10 ms)")
    print(f"  full round trip:                          median {1e3 * statistics.median(rtt):.2f} ms")
    print(f"  of which the server's JPEG decode (timed alone here): median {1e3 * statistics.median(dec):.2f} ms")


def _clients_run(url: str, jpegs: list[bytes], clients: int, calls: int, warmup: int) -> tuple[list[float], float]:
    """``clients`` threads, one session each, ``warmup`` + ``calls`` back-to-back calls; the timed calls
    start together. Returns the timed round trips and the wall time of the timed phase."""
    from panovln_cli.robot.plan_client import PlanClient

    start = threading.Barrier(clients + 1)
    done = threading.Barrier(clients + 1)
    lat: list[list[float]] = [[] for _ in range(clients)]
    errors: list[BaseException] = []

    def robot(c: int) -> None:
        client = PlanClient(url, timeout_s=300)
        step = 0
        try:
            instr = f"walk down the hallway, pass the {c}th door and stop at the stairs"
            for k in range(warmup + calls):
                if k == warmup:
                    start.wait()
                jpeg = jpegs[(c + k) % len(jpegs)]
                r = client.plan(jpeg, instruction=instr, session=f"robot{c}", reset=(k == 0), step=step)
                step += max(1, r.execute)
                if k >= warmup:
                    lat[c].append(r.round_trip_s)
        except BaseException as exc:  # noqa: BLE001 - reported by the main thread
            errors.append(exc)
            start.abort()
        finally:
            client.close()
            try:
                done.wait()
            except threading.BrokenBarrierError:
                pass

    threads = [threading.Thread(target=robot, args=(c,), daemon=True) for c in range(clients)]
    for t in threads:
        t.start()
    try:
        start.wait()
        t0 = time.perf_counter()
        done.wait()
        wall = time.perf_counter() - t0
    except threading.BrokenBarrierError:
        wall = float("nan")
    for t in threads:
        t.join(60)
    if errors:
        raise SystemExit(f"a client failed: {errors[0]}")
    return [x for per in lat for x in per], wall


def concurrent(a: argparse.Namespace) -> None:
    import numpy as np

    from panovln_cli.robot.plan_client import PlanClient
    from panovln_cli.robot.protocol import encode_jpeg

    if not (CHECKPOINT / "panovln_policy.json").is_file():
        raise SystemExit(f"the shipped checkpoint is not in this tree ({CHECKPOINT})")
    base = _panorama(a.width)
    jpegs = [encode_jpeg(np.roll(base, 37 * k, axis=1), 90) for k in range(8)]  # the robots turn
    rows = []
    for max_batch in [a.max_batch, 1] * a.repeats:  # alternated: both settings see the same load drift
        port = _free_port()
        proc = _start(port, "--policy", "tiny", "--max-batch", str(max_batch))
        try:
            probe = PlanClient(f"http://127.0.0.1:{port}", timeout_s=10)
            _wait_ready(probe, proc)
            probe.close()
            load0 = os.getloadavg()[0]
            lat, wall = _clients_run(probe.url, jpegs, a.clients, a.client_calls, warmup=2)
        finally:
            out = _stop(proc)
        batches = [line.split() for line in out.splitlines() if line.startswith("BATCHES")]
        mean_batch = float(batches[-1][2]) if batches else float("nan")
        q = statistics.quantiles(lat, n=20)
        rows.append((max_batch, statistics.median(lat), q[18], len(lat) / wall, mean_batch, load0))
    print(f"/v1/plan, {a.clients} concurrent clients (one session each, {a.client_calls} timed calls each after "
          f"2 warm-up calls), tiny PanoVLN policy ({CHECKPOINT.name}), {a.width}x{a.width // 2} JPEG; "
          f"{os.cpu_count()} CPUs, load avg at start of each setting shown (other processes share the CPU)")
    for mb, p50, p95, rps, mbs, load in rows:
        label = f"batched (max_batch={mb})" if mb > 1 else "unbatched (max_batch=1)"
        print(f"  {label:<26} p50 {1e3 * p50:7.1f} ms  p95 {1e3 * p95:7.1f} ms  {rps:6.2f} req/s  "
              f"mean batch {mbs:4.2f}  load avg {load:.1f}")
    on = [r for r in rows if r[0] > 1]
    off = [r for r in rows if r[0] == 1]
    if on and off:
        med = [statistics.median(r[k] for r in rows_) for rows_ in (on, off) for k in (1, 2, 3)]
        print(f"  medians of {a.repeats}: batched p50 {1e3 * med[0]:.1f} ms p95 {1e3 * med[1]:.1f} ms {med[2]:.2f} req/s; "
              f"unbatched p50 {1e3 * med[3]:.1f} ms p95 {1e3 * med[4]:.1f} ms {med[5]:.2f} req/s; "
              f"batched / unbatched requests/s {med[2] / med[5]:.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mode", choices=["both", "overhead", "concurrent"], default="both")
    ap.add_argument("--calls", type=int, default=300, help="overhead: calls of the one client")
    ap.add_argument("--width", type=int, default=960)
    ap.add_argument("--clients", type=int, default=16, help="concurrent: robots (sessions)")
    ap.add_argument("--client-calls", type=int, default=12, help="concurrent: timed calls per robot")
    ap.add_argument("--max-batch", type=int, default=8, help="concurrent: robot.max_batch of the batched setting")
    ap.add_argument("--repeats", type=int, default=2, help="concurrent: runs of each setting, alternated")
    ap.add_argument("--serve", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--policy", default="zero-cost", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.serve is not None:
        serve(a.serve, a.policy, a.max_batch if a.policy == "tiny" else None)
        return
    if a.mode in ("both", "overhead"):
        overhead(a)
    if a.mode in ("both", "concurrent"):
        concurrent(a)


if __name__ == "__main__":
    main()

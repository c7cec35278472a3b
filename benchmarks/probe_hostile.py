"""Hostile and careless inputs (issue 16): what the policy server and the CLI answer, one line per probe.

Runs against whatever ``panovln_cli`` is importable, so the same script measures an older checkout
(``git worktree add /tmp/old REV; PYTHONPATH=/tmp/old/src python benchmarks/probe_hostile.py``) and
this one, for a before/after table. Server probes use an in-process ASGI client and a scripted policy
(no model); peak memory is Python's traced allocations during the call (numpy buffers included).

    python benchmarks/probe_hostile.py [--skip-cli]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import tracemalloc
from pathlib import Path

import numpy as np


def _jpeg(img: np.ndarray, q: int = 50) -> bytes:
    import cv2

    ok, buf = cv2.imencode(".jpg", img[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, q])
    assert ok
    return buf.tobytes()


def _server():
    from fastapi.testclient import TestClient

    from panovln_cli.config import load_config
    from panovln_cli.policy.base import one_hot_plan
    from panovln_cli.robot.server import create_app

    class Scripted:
        name = "scripted"
        needs_observation = True
        horizon = 18

        def reset(self, episode=None, sim=None):
            pass

        def plan(self, inp):
            return one_hot_plan([1] * 18, 0.99)

    cfg = load_config(None, ["policy.geometry.encoder=none"]).config
    return TestClient(create_app(Scripted(), cfg), raise_server_exceptions=False)


def _post(c, img: bytes, **fields):
    data = {"instruction": "go to the kitchen", "session": "s1", "reset": "true", "step": "0", **fields}
    return c.post("/v1/plan", data=data, files={"image": ("f.jpg", img, "image/jpeg")})


def server_probes() -> list[tuple[str, str]]:
    rows = []
    c = _server()
    ok = _jpeg(np.random.default_rng(0).integers(0, 255, (64, 128, 3), dtype=np.uint8))
    rows.append(("valid 128x64 call", str(_post(c, ok).status_code)))
    big = _jpeg(np.full((4096, 8192, 3), 128, np.uint8))
    tracemalloc.start()
    r = _post(c, big, session="big")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    rows.append((f"8192x4096 JPEG ({len(big) // 1024} KB)", f"{r.status_code}, peak {peak / 2**20:.0f} MB traced"))
    r = _post(c, _jpeg(np.zeros((480, 961, 3), np.uint8)), session="odd")
    r2 = _post(c, ok, session="odd", reset="false", step="1")
    rows.append(("961x480 frame (W = 2H+1), then a valid call", f"{r.status_code}, then {r2.status_code}"))

    def chunks():
        yield b"x" * (1 << 20)
        for _ in range(80):
            yield b"y" * (1 << 20)

    r = c.post("/v1/plan", content=chunks(), headers={"content-type": "multipart/form-data; boundary=b"})
    rows.append(("chunked 81 MB body, no Content-Length", str(r.status_code)))
    r = c.post("/v1/reset", data={"session": "bad name!/.."})
    rows.append(("/v1/reset with a session /v1/plan rejects", str(r.status_code)))
    r = c.get("/v1/plan")
    rows.append(("GET /v1/plan", f"{r.status_code}, Allow: {r.headers.get('allow', '-')}"))
    rows.append(("GET /openapi.json", str(c.get("/openapi.json").status_code)))
    _post(c, ok, session="h")
    r = _post(c, ok, session="h", reset="false", step="4")
    warn = "warnings" in r.json() if r.status_code == 200 else "-"
    rows.append(("call after 4 actions without frames", f"{r.status_code}, warning: {warn}"))
    return rows


def cli_probes() -> list[tuple[str, str]]:
    rows = []
    tmp = Path(tempfile.mkdtemp(prefix="probe-hostile-"))
    ck = tmp / "ck"
    ck.mkdir()
    (ck / "config.json").write_text("{}")
    (ck / "model.safetensors").write_bytes(b"\x00garbage" * 10)
    bad_yaml = tmp / "bad.yaml"
    bad_yaml.write_bytes(b"name: \xff\xfe\n")
    env = {**os.environ, "HF_HUB_OFFLINE": "1"}
    for label, args in (("eval --checkpoint DIR with a corrupt model.safetensors",
                         ["eval", "--checkpoint", str(ck), "--out", str(tmp / "r1"), "--set", "bench.episodes=1"]),
                        ("a non-UTF-8 YAML preset", ["eval", "-c", str(bad_yaml), "--out", str(tmp / "r2")])):
        p = subprocess.run([sys.executable, "-m", "panovln_cli", *args], capture_output=True, text=True, env=env,
                           timeout=600, check=False)
        lines = p.stderr.strip().splitlines()
        last = next((x for x in lines if "error" in x.lower()), lines[-1] if lines else "")[:70]
        rows.append((label, f"exit {p.returncode}: {last}"))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--skip-cli", action="store_true")
    args = ap.parse_args(argv)
    import panovln_cli

    print(f"panovln_cli from {Path(panovln_cli.__file__).parent}")
    rows = server_probes() + ([] if args.skip_cli else cli_probes())
    for label, res in rows:
        print(f"| {label} | {res} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Hostile-input limits of the policy server (issue 16): pixels, odd panoramas, chunked bodies,
session names, step bound, 405 Allow, and that a failed call leaves the session as it was."""

from __future__ import annotations

import numpy as np
import pytest
from fastapi.testclient import TestClient
from robot_helpers import ScriptedPolicy, erp

from panovln_cli.config import load_config
from panovln_cli.policy.base import Plan
from panovln_cli.robot.protocol import MAX_STEP, decode_jpeg, encode_jpeg, jpeg_size
from panovln_cli.robot.server import create_app
from panovln_cli.robot.service import PlanService


def _cfg(*overrides: str):
    return load_config(None, list(overrides)).config


def _client(policy=None, *overrides: str) -> TestClient:
    return TestClient(create_app(policy or ScriptedPolicy(), _cfg(*overrides)), raise_server_exceptions=False)


def _post(c, img: bytes, **fields):
    data = {"instruction": "go to the kitchen", "session": "s1", "reset": "true", "step": "0", **fields}
    return c.post("/v1/plan", data=data, files={"image": ("f.jpg", img, "image/jpeg")})


def _big_flat_jpeg(w: int, h: int) -> bytes:
    return encode_jpeg(np.full((h, w, 3), 128, np.uint8), 50)  # few bytes, many pixels


def test_pixel_count_is_checked_from_the_header_before_decoding(monkeypatch):
    import cv2

    big = _big_flat_jpeg(4096, 2048)
    assert jpeg_size(big) == (4096, 2048) and len(big) < 200_000
    decoded = []
    real = cv2.imdecode
    monkeypatch.setattr(cv2, "imdecode", lambda *a: decoded.append(1) or real(*a))
    c = _client(None, "robot.max_pixels=2000000")
    r = _post(c, big)
    assert r.status_code == 413 and r.json()["error"] == "image too large"
    assert "robot.max_pixels" in r.json()["detail"] and "4096x2048" in r.json()["detail"]
    assert decoded == []  # refused from the header: no pixel was decoded
    assert _post(c, encode_jpeg(erp(64))).status_code == 200
    # the wrong aspect ratio is also known from the header (422 before decoding)
    r = _post(c, encode_jpeg(np.zeros((40, 40, 3), np.uint8)))
    assert r.status_code == 422 and len(decoded) == 1


def test_server_memory_is_bounded_by_sessions_times_history_not_arrival_size():
    """N sessions x full history of max-size panoramas: stored bytes stay under the configured bound."""
    pol = ScriptedPolicy()
    cfg = _cfg("robot.max_sessions=3", "robot.session_history=4", "robot.max_pixels=33554432")
    svc = PlanService(pol, cfg)
    c = TestClient(create_app(pol, cfg, service=svc), raise_server_exceptions=False)
    huge = _big_flat_jpeg(2048, 1024)  # 2 Mpx arriving; stored at 448x224
    for s in range(5):  # more sessions than max_sessions: the oldest are dropped
        for k in range(6):  # more calls than session_history: the oldest frames are dropped
            r = _post(c, huge, session=f"s{s}", reset="true" if k == 0 else "false", step=str(k))
            assert r.status_code == 200, r.text
    bound = svc.memory_bound_bytes()
    assert bound == 3 * 4 * 448 * 224 * 3  # sessions x frames x one 448x224 RGB frame: 3.6 MB
    assert svc.stored_bytes() == bound  # full, and not a byte more
    assert bound < 3 * 4 * 2048 * 1024 * 3 / 20  # arrival-size storage would be ~21x larger
    assert len(svc.sessions()) == 3


class StrictErpPolicy(ScriptedPolicy):
    """Like the real policy: refuses an ERP that is not exactly 2:1."""

    def plan(self, inp) -> Plan:
        h, w = inp.observation.shape[:2]
        if w != 2 * h:
            raise ValueError(f"ERP observations must be 2:1, got {w}x{h}")
        return super().plan(inp)


@pytest.mark.parametrize("width", [127, 129])
def test_w_2h_plus_minus_one_is_accepted_and_resized(width):
    pol = StrictErpPolicy()
    c = _client(pol)
    img = np.random.default_rng(0).integers(0, 255, (64, width, 3), dtype=np.uint8)
    assert decode_jpeg(encode_jpeg(img)).shape == (64, width, 3)
    assert _post(c, encode_jpeg(erp(64))).status_code == 200
    r = _post(c, encode_jpeg(img), reset="false", step="4")
    assert r.status_code == 200, r.text
    assert pol.inputs[-1].observation.shape == (64, 128, 3)
    assert _post(c, encode_jpeg(erp(64)), reset="false", step="8").status_code == 200  # and it goes on


class FailOncePolicy(ScriptedPolicy):
    """Raises on the given call numbers (0-based), plans normally otherwise."""

    def __init__(self, fail_on):
        super().__init__()
        self.fail_on_calls = set(fail_on)

    def plan(self, inp):
        if len(self.inputs) in self.fail_on_calls:
            self.inputs.append(inp)
            raise RuntimeError("injected")
        return super().plan(inp)


def test_a_failed_call_leaves_the_session_as_it_was():
    pol = FailOncePolicy(fail_on={1, 3})
    svc = PlanService(pol, _cfg())
    c = TestClient(create_app(pol, _cfg(), service=svc), raise_server_exceptions=False)
    assert _post(c, encode_jpeg(erp(32, seed=0))).status_code == 200
    before = svc._sessions["s1"]
    frames, step = list(before.history.frames), before.step
    assert _post(c, encode_jpeg(erp(32, seed=1)), reset="false", step="4").status_code == 500
    after = svc._sessions["s1"]
    assert after.step == step and len(after.history) == len(frames)
    assert all(a is b for a, b in zip(after.history.frames, frames))
    # the same step is accepted again (the failed call did not advance it) and history is intact
    assert _post(c, encode_jpeg(erp(32, seed=2)), reset="false", step="4").status_code == 200
    assert len(pol.inputs[-1].history) == 2
    # a failed reset keeps the old trial open
    assert _post(c, encode_jpeg(erp(32, seed=3)), reset="true", step="0", instruction="other").status_code == 500
    assert svc._sessions["s1"].instruction == "go to the kitchen" and svc._sessions["s1"].step == 4
    assert _post(c, encode_jpeg(erp(32, seed=4)), reset="false", step="8").status_code == 200


def test_oversized_chunked_body_is_413():
    c = _client(None, "robot.max_request_mb=0.01")
    boundary = "xyzBOUNDARY"

    def chunks():
        yield (f"--{boundary}\r\nContent-Disposition: form-data; name=\"image\"; filename=\"f.jpg\"\r\n"
               "Content-Type: image/jpeg\r\n\r\n").encode()
        for _ in range(40):
            yield b"\xff" * 1024
        yield f"\r\n--{boundary}--\r\n".encode()

    headers = {"content-type": f"multipart/form-data; boundary={boundary}"}
    r = c.post("/v1/plan", content=chunks(), headers=headers)
    assert "content-length" not in {k.lower() for k in r.request.headers}  # really chunked
    assert r.status_code == 413 and r.json()["error"] == "request too large", r.text
    r = c.post("/v1/reset", content=(b"{" * 1024 for _ in range(40)), headers={"content-type": "application/json"})
    assert r.status_code == 413, r.text
    assert _post(c, encode_jpeg(erp(16))).status_code == 200  # still serving


@pytest.mark.parametrize("name", ["a b", "../x", "x" * 129, "s#1", "ü"])
def test_reset_applies_the_plan_session_rule(name):
    c = _client()
    assert _post(c, encode_jpeg(erp(16)), session=name).status_code == 422
    r = c.post("/v1/reset", data={"session": name})
    assert r.status_code == 422 and "session" in r.json()["detail"]
    assert c.post("/v1/reset", json={"session": name}).status_code == 422
    assert c.post("/v1/reset", json={"session": 5}).status_code == 422


def test_step_bound_is_documented_and_enforced():
    from pathlib import Path

    c = _client()
    assert _post(c, encode_jpeg(erp(16)), step=str(MAX_STEP)).status_code == 200
    r = _post(c, encode_jpeg(erp(16)), step=str(MAX_STEP + 1))
    assert r.status_code == 422 and "step" in r.json()["detail"]
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert "0 ≤ step ≤ 1,000,000" in readme and MAX_STEP == 1_000_000
    step = c.get("/openapi.json").json()["paths"]["/v1/plan"]["post"]["requestBody"]["content"][
        "multipart/form-data"]["schema"]["properties"]["step"]
    assert step["minimum"] == 0 and step["maximum"] == MAX_STEP


def test_405_carries_an_allow_header():
    c = _client()
    r = c.get("/v1/plan")
    assert r.status_code == 405 and r.headers["allow"] == "POST"
    assert set(r.json()) == {"error", "detail"}
    r = c.delete("/v1/health")
    assert r.status_code == 405 and "GET" in r.headers["allow"]

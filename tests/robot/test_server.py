"""The policy server over HTTP (in-process ASGI client): plan, sessions, auth, malformed input."""

from __future__ import annotations

import random

import numpy as np
import pytest
from fastapi.testclient import TestClient
from robot_helpers import ScriptedPolicy, erp

from panovln_cli.config import load_config
from panovln_cli.erp import resize
from panovln_cli.robot.protocol import encode_jpeg
from panovln_cli.robot.server import create_app


def _cfg(*overrides: str):
    return load_config(None, list(overrides)).config


def _client(policy=None, *overrides: str, token: str | None = None) -> TestClient:
    app = create_app(policy or ScriptedPolicy(), _cfg(*overrides), token=token)
    return TestClient(app, raise_server_exceptions=False)


def _post(c: TestClient, img: bytes | None = None, **fields):
    data = {"instruction": "go to the kitchen", "session": "s1", "reset": "true", "step": "0"}
    data.update({k: v for k, v in fields.items() if v is not None})
    for k in [k for k, v in fields.items() if v is None]:
        data.pop(k, None)
    files = {"image": ("f.jpg", encode_jpeg(erp()) if img is None else img, "image/jpeg")}
    return c.post("/v1/plan", data=data, files=files)


def test_plan_returns_design_fields_and_cge_prefix():
    pol = ScriptedPolicy([[1, 1, 2, 1, 1, 3, 1, 1, 0] + [0] * 9], confidence=0.99)
    c = _client(pol)
    r = _post(c)
    assert r.status_code == 200, r.text
    body = r.json()
    assert set(body) == {"actions", "uncertainty", "execute", "latency_s", "model", "session"}
    assert body["actions"][:3] == ["forward", "forward", "left"] and len(body["actions"]) == 18
    assert len(body["uncertainty"]) == 18 and all(u >= 0 for u in body["uncertainty"])
    # u = -log 0.99 ~ 0.01 each: CGE keeps going up to the predicted stop (inclusive)
    assert body["execute"] == 9
    assert body["session"] == "s1" and body["model"] == "scripted"
    assert c.get("/v1/health").json() == {"status": "ok", "model": "scripted"}


def test_low_confidence_plan_executes_min_execution():
    c = _client(ScriptedPolicy([[1] * 18], confidence=0.3))
    assert _post(c).json()["execute"] == 4  # E_min (Appendix A)


def test_fixed_strategy_from_config():
    c = _client(ScriptedPolicy([[1] * 18]), "cge.strategy=fixed", "cge.fixed_k=3")
    assert _post(c).json()["execute"] == 3


def test_session_history_kept_and_bounded():
    pol = ScriptedPolicy()
    c = _client(pol, "robot.session_history=5")
    assert _post(c, step="0").status_code == 200
    for k in range(1, 8):
        assert _post(c, encode_jpeg(erp(seed=k)), reset="false", step=str(4 * k)).status_code == 200
    last = pol.inputs[-1]
    assert len(last.history) == 8 and last.step == 28
    assert len(last.history.frames) == 5  # only the latest frames are retained
    with pytest.raises(IndexError):
        last.history.frame(0)
    # history frames are stored at the policy's history size (policy.history_erp_size), not as they arrive
    np.testing.assert_array_equal(last.history.frame(7), resize(last.observation, 448, 224))
    assert pol.resets == 1


@pytest.mark.parametrize("reduced", [True, False])
def test_jpegs_are_decoded_at_the_smallest_scale_that_covers_the_policys_sizes(reduced):
    """robot.decode_reduced: a 960x480 panorama for a policy that resizes it to at most 256x128 is decoded
    at 1/2 scale (480x240), its frames at 1/4 (240x120, then the 128x64 history size); off: full size."""
    pol = ScriptedPolicy()
    sizes = ["policy.current_erp_size=[256,128]", "policy.history_erp_size=[128,64]",
             f"robot.decode_reduced={str(reduced).lower()}"]
    c = _client(pol, *sizes)
    big = encode_jpeg(erp(480, seed=1))
    assert _post(c, big).status_code == 200
    frames = [("frames", ("f.jpg", encode_jpeg(erp(480, seed=k)), "image/jpeg")) for k in (2, 3)]
    data = {"instruction": "go to the kitchen", "session": "s1", "reset": "false", "step": "3"}
    r = c.post("/v1/plan", data=data, files=[("image", ("f.jpg", big, "image/jpeg"))] + frames)
    assert r.status_code == 200, r.text
    last = pol.inputs[-1]
    assert last.observation.shape == ((240, 480, 3) if reduced else (480, 960, 3))
    assert last.history.frame(1).shape == (64, 128, 3)
    full = resize(erp(480, seed=2), 128, 64).astype(float)  # the frame, from the raw panorama
    assert np.abs(last.history.frame(1).astype(float) - full).mean() < 6.0  # JPEG's error, either way


def test_unknown_session_bad_step_and_reset_endpoint():
    c = _client()
    r = _post(c, reset="false", session="nope")
    assert r.status_code == 404 and r.json()["error"] == "unknown session"
    assert _post(c, step="8").status_code == 200
    r = _post(c, reset="false", step="4")
    assert r.status_code == 409 and r.json()["error"] == "bad step"
    r = _post(c, reset="false", step="12", instruction="something else")
    assert r.status_code == 409
    r = c.post("/v1/reset", data={"session": "s1"})
    assert r.status_code == 200 and r.json() == {"session": "s1", "existed": True}
    assert c.post("/v1/reset", json={"session": "s1"}).json()["existed"] is False
    assert _post(c, reset="false", step="12").status_code == 404


def test_bearer_token():
    c = _client(None, token="s3cret")
    assert _post(c).status_code == 401
    assert c.get("/v1/health").status_code == 200
    data = {"instruction": "go", "session": "a", "reset": "true", "step": "0"}
    files = {"image": ("f.jpg", encode_jpeg(erp()), "image/jpeg")}
    r = c.post("/v1/plan", data=data, files=files, headers={"Authorization": "Bearer s3cret"})
    assert r.status_code == 200
    r = c.post("/v1/plan", data=data, files=files, headers={"Authorization": "Bearer wrong"})
    assert r.status_code == 401 and set(r.json()) == {"error", "detail"}


def test_token_env_must_be_set(monkeypatch):
    from panovln_cli.errors import ConfigError

    monkeypatch.delenv("PANOVLN_TEST_TOKEN", raising=False)
    with pytest.raises(ConfigError, match="PANOVLN_TEST_TOKEN"):
        create_app(ScriptedPolicy(), _cfg("robot.token_env=PANOVLN_TEST_TOKEN"))
    monkeypatch.setenv("PANOVLN_TEST_TOKEN", "abc")
    c = TestClient(create_app(ScriptedPolicy(), _cfg("robot.token_env=PANOVLN_TEST_TOKEN")))
    assert _post(c).status_code == 401


def test_request_size_limit():
    c = _client(None, "robot.max_request_mb=0.01")
    r = _post(c, encode_jpeg(erp(256)))
    assert r.status_code == 413 and r.json()["error"] == "request too large"
    assert _post(c, encode_jpeg(erp(16))).status_code == 200  # still serving


def test_policy_failure_is_500_and_server_keeps_serving():
    c = _client(ScriptedPolicy(fail_on=0))
    r = _post(c)
    assert r.status_code == 500 and "injected" in r.json()["detail"]
    assert _post(c).status_code == 200


def _malformed_requests(rng: random.Random):
    """Yield (description, kwargs for client.request, expected status range)."""
    good = encode_jpeg(erp())
    square = encode_jpeg(np.zeros((32, 32, 3), np.uint8))
    png = b"\x89PNG\r\n\x1a\n" + bytes(rng.randrange(256) for _ in range(64))
    base = {"instruction": "go", "session": "s", "reset": "false", "step": "0"}
    cases = []
    for drop in ("instruction", "session", "step"):
        cases.append(("missing " + drop, {k: v for k, v in base.items() if k != drop}, good))
    cases += [
        ("not a jpeg", {**base, "reset": "true"}, png),
        ("truncated jpeg", {**base, "reset": "true"}, good[: len(good) // 3]),
        ("jpeg magic then junk", {**base, "reset": "true"}, b"\xff\xd8\xff" + bytes(200)),
        ("square image", {**base, "reset": "true"}, square),
        ("empty image", {**base, "reset": "true"}, b""),
        ("unknown session", {**base, "session": "ghost"}, good),
        ("negative step", {**base, "reset": "true", "step": "-3"}, good),
        ("step not int", {**base, "reset": "true", "step": "four"}, good),
        ("reset not bool", {**base, "reset": "maybe"}, good),
        ("blank instruction", {**base, "reset": "true", "instruction": "   "}, good),
        ("bad session chars", {**base, "reset": "true", "session": "a b/../c"}, good),
        ("huge session", {**base, "reset": "true", "session": "x" * 500}, good),
    ]
    for _ in range(300):
        desc, fields, img = cases[rng.randrange(len(cases))]
        kind = rng.randrange(5)
        if kind == 0:
            yield desc, {"data": fields, "files": {"image": ("f.jpg", img, "image/jpeg")}}
        elif kind == 1:  # no image part
            yield "no image", {"data": {**fields, "reset": "true"}}
        elif kind == 2:  # image as a text field
            yield "image as text", {"data": {**fields, "image": "hello"}}
        elif kind == 3:  # raw garbage body
            body = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 300)))
            ctype = rng.choice(["multipart/form-data; boundary=xyz", "application/json", "text/plain",
                                "multipart/form-data"])
            yield "garbage body", {"content": body, "headers": {"content-type": ctype}}
        else:
            yield desc, {"data": fields, "files": {"image": ("f.jpg", img, "image/jpeg")}}


def test_hundreds_of_malformed_requests_rejected_without_dying():
    c = _client()
    rng = random.Random(0)
    statuses = []
    for desc, kw in _malformed_requests(rng):
        r = c.post("/v1/plan", **kw)
        assert 400 <= r.status_code < 500, (desc, r.status_code, r.text)
        body = r.json()
        assert set(body) == {"error", "detail"} and body["detail"], desc
        statuses.append(r.status_code)
    assert len(statuses) == 300 and len(set(statuses)) >= 4
    assert _post(c, session="after").status_code == 200


def test_busy_port_is_a_clear_error():
    import socket

    from panovln_cli.errors import ServerError
    from panovln_cli.robot.server import serve

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        with pytest.raises(ServerError, match="cannot listen"):
            serve(create_app(ScriptedPolicy(), _cfg()), "127.0.0.1", port)


@pytest.mark.slow
def test_serves_the_tiny_panovln_policy():
    """The real policy class (tiny random-init Qwen3.5 network) behind the server, with history."""
    from panovln_cli.policy.base import make_policy

    cfg = load_config("base/cpu", ["policy.name=panovln"]).config
    c = TestClient(create_app(make_policy("panovln", cfg), cfg))
    for k in range(3):
        r = _post(c, encode_jpeg(erp(64, seed=k)), reset="true" if k == 0 else "false", step=str(4 * k))
        assert r.status_code == 200, r.text
        body = r.json()
        assert len(body["actions"]) == cfg.policy.horizon and 1 <= body["execute"] <= cfg.policy.horizon
        assert body["model"] == "panovln:tiny:qwen3_5" and body["latency_s"] > 0

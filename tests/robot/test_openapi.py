"""``GET /openapi.json``: the published contract of the policy server (issue 16, item 5)."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys

import pytest
from fastapi.testclient import TestClient
from robot_helpers import ScriptedPolicy

from panovln_cli.config import load_config
from panovln_cli.robot.openapi import ERROR_CODES
from panovln_cli.robot.server import create_app


def test_openapi_json_describes_the_real_fields_responses_and_errors():
    cfg = load_config(None, ["robot.max_pixels=123456", "robot.max_frames_per_call=7"]).config
    c = TestClient(create_app(ScriptedPolicy(), cfg))
    r = c.get("/openapi.json")
    assert r.status_code == 200
    doc = r.json()
    plan = doc["paths"]["/v1/plan"]["post"]
    form = plan["requestBody"]["content"]["multipart/form-data"]["schema"]
    assert set(form["properties"]) == {"image", "instruction", "session", "reset", "step", "frames"}
    frames = form["properties"]["frames"]
    assert frames["type"] == "array" and frames["items"]["format"] == "binary" and frames["maxItems"] == 7
    assert "robot.max_frames_per_call" in frames["description"] and "7 frames per call" in doc["info"]["description"]
    assert set(form["required"]) == {"image", "instruction", "session", "step"}
    assert form["properties"]["image"]["format"] == "binary" and "123456" in form["properties"]["image"]["description"]
    assert {int(k) for k in plan["responses"]} == {200, *ERROR_CODES}
    ok = plan["responses"]["200"]["content"]["application/json"]["schema"]
    assert set(ok["required"]) == {"actions", "uncertainty", "execute", "latency_s", "model", "session"}
    assert ok["properties"]["warnings"] == {**ok["properties"]["warnings"], "type": "array", "items": {"type": "string"}}
    assert set(ok["properties"]) == set(ok["required"]) | {"warnings"} and ok["additionalProperties"] is False
    reset = doc["paths"]["/v1/reset"]["post"]["requestBody"]["content"]
    session_rule = form["properties"]["session"]
    assert all(v["schema"]["properties"]["session"] == session_rule for v in reset.values())
    assert "/v1/health" in doc["paths"] and doc["components"]["schemas"]["Error"]["required"] == ["error", "detail"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


SERVER = """
import sys
from panovln_cli.config import load_config
from panovln_cli.policy.base import make_policy
from panovln_cli.robot.server import create_app, serve
cfg = load_config(None, ["policy.name=forward"]).config
serve(create_app(make_policy("forward", cfg), cfg), "127.0.0.1", int(sys.argv[1]))
"""


@pytest.mark.slow
def test_schemathesis_against_the_live_server(tmp_path):
    """Fuzz the live server from its own schema: 0 server errors, 0 schema/status/header violations.

    ``positive_data_acceptance`` is left out: a schema cannot say "a decodable 2:1 JPEG", so
    schema-valid random bytes are rightly refused with 400/415/422 (documented codes)."""
    exe = shutil.which("schemathesis") or shutil.which("st")
    if exe is None:
        pytest.skip("schemathesis is not installed (pip install -e '.[dev]')")
    port = _free_port()
    server = subprocess.Popen([sys.executable, "-c", SERVER, str(port)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE)
    try:
        url = f"http://127.0.0.1:{port}/openapi.json"
        checks = ("not_a_server_error,status_code_conformance,content_type_conformance,response_headers_conformance,"
                  "response_schema_conformance,negative_data_rejection,unsupported_method,allow_header_conformance")
        run = subprocess.run([exe, "run", url, "--max-examples", "60", "--seed", "16", "--checks", checks,
                              "--wait-for-schema", "60", "--request-timeout", "10", "--no-color"],
                             capture_output=True, text=True, timeout=600, cwd=tmp_path, check=False,
                             env={**os.environ, "SCHEMATHESIS_HOOKS": ""})
        out = run.stdout + run.stderr
        assert run.returncode == 0, out[-6000:]
        assert "generated" in out and "ST2" not in out and "ST1" not in out, out[-6000:]
        assert server.poll() is None  # the server survived
    finally:
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()

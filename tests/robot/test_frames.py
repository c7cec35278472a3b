"""History spacing (issue 16 item 13, DESIGN §4.6): ``/v1/plan`` takes the observations between two
calls as ``frames``, the server checks their count against the change in ``step`` and keeps one
history frame per executed action; calls without them still work, with a warning; the sync and
async trial loops send E - 1 frames."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from fastapi.testclient import TestClient
from robot_helpers import FakeRobot, LiveServer, ScriptedPolicy

from panovln_cli.config import load_config
from panovln_cli.fileio import read_jsonl
from panovln_cli.robot.client import run_trial
from panovln_cli.robot.plan_client import PlanClient
from panovln_cli.robot.protocol import PlanRequest, ProtocolError, encode_jpeg, expected_frames
from panovln_cli.robot.server import create_app
from panovln_cli.robot.service import PlanService

F, S = 1, 0


def _cfg(*overrides: str):
    return load_config(None, list(overrides)).config


def flat(v: int, h: int = 16) -> np.ndarray:
    """A uniform panorama of intensity ``v``: survives JPEG and resizing, so history frames are identifiable."""
    return np.full((h, 2 * h, 3), int(v), np.uint8)


def level(frame: np.ndarray) -> int:
    return round(float(np.asarray(frame)[..., 0].mean()))  # GridSim draws channel 0 only


def _levels(history) -> list[int]:
    return [level(history.frame(k)) for k in range(history.offset, len(history))]


def _req(step: int, reset: bool = False, session: str = "s1", instruction: str = "go to the kitchen"):
    return PlanRequest(instruction=instruction, session=session, reset=reset, step=step)


# --------------------------------------------------------------------------- the rule


def test_expected_frames_rule():
    assert expected_frames(0, None) == 0  # a trial opened at step 0 (what clients do)
    assert expected_frames(5, None) == 5  # opened at step 5: the observations at steps 0..4
    assert expected_frames(4, 0) == 3  # E = 4 executed actions -> E - 1
    assert expected_frames(5, 4) == 0  # E = 1
    assert expected_frames(4, 4) == 0  # nothing executed


# --------------------------------------------------------------------------- the service


def test_history_holds_one_frame_per_executed_action_and_the_count_is_checked():
    pol = ScriptedPolicy()
    svc = PlanService(pol, _cfg())
    r = svc.plan(_req(0, reset=True), flat(0))
    assert r.warnings is None and len(pol.inputs[-1].history) == 1
    r = svc.plan(_req(4), flat(40), [flat(10), flat(20), flat(30)])
    assert r.warnings is None
    hist = pol.inputs[-1].history
    assert len(hist) == 5 == pol.inputs[-1].step + 1 and _levels(hist) == [0, 10, 20, 30, 40]
    # a wrong count is a 422 naming both counts, and the session stays as it was
    before = svc._sessions["s1"]
    frames = list(before.history.frames)
    for wrong in ([flat(50)] * 2, [flat(50)] * 4):
        with pytest.raises(ProtocolError) as exc:
            svc.plan(_req(8), flat(80), wrong)
        assert exc.value.status == 422 and exc.value.error == "frames mismatch"
        assert f"sent {len(wrong)} 'frames'" in exc.value.detail and "needs 3" in exc.value.detail
        assert "step 4 to 8" in exc.value.detail
        after = svc._sessions["s1"]
        assert after.step == 4 and all(a is b for a, b in zip(after.history.frames, frames))
        assert len(after.history) == 5
    # one executed action: no frames, one more history frame, no warning
    r = svc.plan(_req(5), flat(50))
    assert r.warnings is None and _levels(pol.inputs[-1].history) == [0, 10, 20, 30, 40, 50]
    # nothing executed: the newer view replaces the newest frame (frames would be a mismatch)
    with pytest.raises(ProtocolError, match="needs 0"):
        svc.plan(_req(5), flat(55), [flat(1)])
    svc.plan(_req(5), flat(55))
    assert _levels(pol.inputs[-1].history) == [0, 10, 20, 30, 40, 55]
    assert _levels(svc._sessions["s1"].history) == [0, 10, 20, 30, 40, 55]


def test_a_reset_call_carries_the_observations_before_its_step():
    pol = ScriptedPolicy()
    svc = PlanService(pol, _cfg())
    with pytest.raises(ProtocolError, match="reset call at step s carries s frames"):
        svc.plan(_req(3, reset=True), flat(30), [flat(10), flat(20)])
    assert svc.sessions() == []  # the refused reset opened nothing
    svc.plan(_req(3, reset=True), flat(30), [flat(0), flat(10), flat(20)])
    assert _levels(pol.inputs[-1].history) == [0, 10, 20, 30]
    # and a reset on an open session starts from nothing again
    svc.plan(_req(0, reset=True), flat(99))
    assert _levels(pol.inputs[-1].history) == [99]


def test_calls_without_frames_still_work_and_carry_a_warning():
    pol = ScriptedPolicy()
    svc = PlanService(pol, _cfg())
    svc.plan(_req(0, reset=True), flat(0))
    r = svc.plan(_req(4), flat(40))  # an older client: one frame per call
    (w,) = r.warnings
    assert "one frame per call" in w and "'frames'" in w and "(3 here)" in w and "step 4 to 8" not in w
    assert "from step 0 to 4" in w
    assert _levels(pol.inputs[-1].history) == [0, 40]  # as before: the image only
    r = svc.plan(_req(8, reset=True), flat(80))  # a trial opened at step 8 lacks 8 observations
    assert "(8 here)" in r.warnings[0] and "trial start" in r.warnings[0]


def test_frames_are_stored_at_the_history_size_and_bounded_by_session_history():
    pol = ScriptedPolicy()
    svc = PlanService(pol, _cfg("robot.session_history=4"))
    svc.plan(_req(0, reset=True), flat(0, 64))
    svc.plan(_req(6), flat(60, 64), [flat(10 * k, 64) for k in range(1, 6)])
    hist = svc._sessions["s1"].history
    assert len(hist) == 7 and hist.offset == 3 and len(hist.frames) == 4
    assert _levels(hist) == [30, 40, 50, 60]
    assert all(f.shape == (224, 448, 3) for f in hist.frames)  # policy.history_erp_size, not 128x64
    assert svc.stored_bytes() <= svc.memory_bound_bytes()


# --------------------------------------------------------------------------- HTTP


def _client(policy=None, *overrides: str) -> TestClient:
    return TestClient(create_app(policy or ScriptedPolicy(), _cfg(*overrides)), raise_server_exceptions=False)


def _post(c: TestClient, img: bytes, frames=(), **fields):
    data = {"instruction": "go to the kitchen", "session": "s1", "reset": "false", "step": "0", **fields}
    files = [("image", ("f.jpg", img, "image/jpeg"))]
    files += [("frames", (f"p{k}.jpg", f, "image/jpeg")) for k, f in enumerate(frames)]
    return c.post("/v1/plan", data=data, files=files)


def _ok_schema(c: TestClient) -> dict:
    return c.get("/openapi.json").json()["paths"]["/v1/plan"]["post"]["responses"]["200"]["content"][
        "application/json"]["schema"]


def test_frames_over_http_and_the_warning_matches_the_schema():
    jsonschema = pytest.importorskip("jsonschema")
    pol = ScriptedPolicy()
    c = _client(pol)
    r = _post(c, encode_jpeg(flat(0)), reset="true")
    assert r.status_code == 200 and "warnings" not in r.json()
    r = _post(c, encode_jpeg(flat(40)), [encode_jpeg(flat(v)) for v in (10, 20, 30)], step="4")
    assert r.status_code == 200, r.text
    assert "warnings" not in r.json()
    jsonschema.validate(r.json(), _ok_schema(c))
    assert _levels(pol.inputs[-1].history) == [0, 10, 20, 30, 40]
    r = _post(c, encode_jpeg(flat(50)), [encode_jpeg(flat(45))], step="8")
    assert r.status_code == 422 and set(r.json()) == {"error", "detail"}
    assert r.json()["error"] == "frames mismatch" and "needs 3" in r.json()["detail"]
    r = _post(c, encode_jpeg(flat(80)), step="8")  # an older client
    assert r.status_code == 200 and len(r.json()["warnings"]) == 1
    jsonschema.validate(r.json(), _ok_schema(c))
    assert _levels(pol.inputs[-1].history) == [0, 10, 20, 30, 40, 80]


def _big_flat_jpeg(w: int, h: int) -> bytes:
    return encode_jpeg(np.full((h, w, 3), 128, np.uint8), 50)


@pytest.mark.parametrize("bad, status, error", [
    (b"\x89PNG\r\n\x1a\n" + bytes(64), 415, "invalid image"),
    (encode_jpeg(np.zeros((32, 32, 3), np.uint8)), 422, "invalid image"),  # not 2:1
    (_big_flat_jpeg(4096, 2048), 413, "image too large"),  # > robot.max_pixels
    (b"\xff\xd8\xff" + bytes(200), 400, "invalid image"),  # no frame header
    (b"", 400, "invalid image"),
])
def test_every_frame_goes_through_the_image_header_checks_before_any_decoding(monkeypatch, bad, status, error):
    import cv2

    pol = ScriptedPolicy()
    svc = PlanService(pol, _cfg("robot.max_pixels=2000000"))
    c = TestClient(create_app(pol, _cfg("robot.max_pixels=2000000"), service=svc), raise_server_exceptions=False)
    assert _post(c, encode_jpeg(flat(0)), reset="true").status_code == 200
    decoded = []
    real = cv2.imdecode
    monkeypatch.setattr(cv2, "imdecode", lambda *a: decoded.append(1) or real(*a))
    good = encode_jpeg(flat(10))
    r = _post(c, encode_jpeg(flat(40)), [good, bad, good], step="4")
    assert r.status_code == status and r.json()["error"] == error, r.text
    assert "'frames' part 1" in r.json()["detail"]
    assert decoded == []  # refused from the headers: not even the good parts were decoded
    assert svc._sessions["s1"].step == 0 and len(svc._sessions["s1"].history) == 1
    assert _post(c, encode_jpeg(flat(40)), [good] * 3, step="4").status_code == 200  # still serving


def test_frames_per_call_limit_is_422_and_documented():
    c = _client(None, "robot.max_frames_per_call=3")
    assert _post(c, encode_jpeg(flat(0)), reset="true").status_code == 200
    jpeg = encode_jpeg(flat(10))
    for n in (4, 40):  # one over the limit, and a flood past the form parser's file cap
        r = _post(c, jpeg, [jpeg] * n, step=str(n + 1))
        assert r.status_code == 422 and r.json()["error"] == "too many frames", r.text
        assert "robot.max_frames_per_call = 3" in r.json()["detail"]
    assert _post(c, jpeg, [jpeg] * 3, step="4").status_code == 200
    doc = c.get("/openapi.json").json()
    assert "robot.max_frames_per_call" in doc["info"]["description"]
    assert "max_frames_per_call" in doc["paths"]["/v1/plan"]["post"]["responses"]["422"]["description"]
    off = _client(None, "robot.max_frames_per_call=0")
    assert _post(off, jpeg, [jpeg], step="2", reset="true").status_code == 422


def test_frames_must_be_files_and_image_must_be_one():
    c = _client()
    assert _post(c, encode_jpeg(flat(0)), reset="true").status_code == 200
    data = {"instruction": "go to the kitchen", "session": "s1", "reset": "false", "step": "2", "frames": "hello"}
    r = c.post("/v1/plan", data=data, files={"image": ("f.jpg", encode_jpeg(flat(20)), "image/jpeg")})
    assert r.status_code == 422 and r.json()["error"] == "invalid frames"
    two = [("image", ("a.jpg", encode_jpeg(flat(10)), "image/jpeg")),
           ("image", ("b.jpg", encode_jpeg(flat(20)), "image/jpeg"))]
    r = c.post("/v1/plan", data={**data, "frames": None}, files=two)
    assert r.status_code == 422 and "exactly one 'image'" in r.json()["detail"]


def test_plan_client_sends_frames_and_reads_warnings():
    pol = ScriptedPolicy()
    with LiveServer(create_app(pol, _cfg())) as srv:
        client = PlanClient(srv.url, timeout_s=10)
        try:
            r = client.plan(encode_jpeg(flat(0)), instruction="go", session="c", reset=True, step=0)
            assert r.warnings == ()
            r = client.plan(encode_jpeg(flat(30)), instruction="go", session="c", reset=False, step=3,
                            frames=[encode_jpeg(flat(10)), encode_jpeg(flat(20))])
            assert r.warnings == () and _levels(pol.inputs[-1].history) == [0, 10, 20, 30]
            r = client.plan(encode_jpeg(flat(60)), instruction="go", session="c", reset=False, step=6)
            assert len(r.warnings) == 1 and "'frames'" in r.warnings[0]
        finally:
            client.close()


# --------------------------------------------------------------------------- the trial loop


class LevelRobot(FakeRobot):
    """Its camera shows ``5 x actions executed``: every history frame tells which step it was taken at."""

    def capture(self):
        self.captures += 1
        return flat(5 * len(self.actions))


def _check_history(pol: ScriptedPolicy, scale: int) -> None:
    for inp in pol.inputs:
        assert len(inp.history) == inp.step + 1  # one frame per executed action, plus the start
        assert _levels(inp.history) == [scale * k for k in range(inp.step + 1)]


def test_sync_trial_sends_e_minus_1_frames_and_history_grows_one_per_action(tmp_path):
    plans = [[F] * 18, [F] * 18, [F, F, S] + [S] * 15]
    cfg = _cfg()
    robot = LevelRobot(step_s=0.001)
    pol = ScriptedPolicy(plans, 0.99)
    with LiveServer(create_app(pol, cfg)) as srv:
        res = run_trial(robot, cfg, "go", tmp_path, server_url=srv.url)
    assert res.reason == "stop" and res.steps == 38
    ev = list(read_jsonl(tmp_path / "TRIAL.jsonl"))
    reqs = [e for e in ev if e["event"] == "request"]
    assert [r["step"] for r in reqs] == [0, 18, 36] and [r["frames"] for r in reqs] == [0, 17, 17]
    assert not any("warnings" in e for e in ev if e["event"] == "response")
    _check_history(pol, 5)
    # one capture per executed action but the last before a request (that one is the image) and the stop
    assert robot.captures == 3 + 17 + 17 + 1


def test_async_trial_sends_the_frames_of_the_actions_still_to_run(tmp_path):
    plans = [[F] * 8 + [S] * 10] * 3 + [[S] * 18]
    cfg = _cfg("cge.strategy=fixed", "cge.fixed_k=8", "robot.async_min_tail=3")
    robot = LevelRobot(0.02)
    pol = ScriptedPolicy(plans, 0.99)
    with LiveServer(create_app(pol, cfg)) as srv:
        res = run_trial(robot, cfg, "go", tmp_path, server_url=srv.url, asynchronous=True)
    assert res.reason == "stop" and res.calls == 4 and res.steps == 24
    ev = list(read_jsonl(tmp_path / "TRIAL.jsonl"))
    reqs = [e for e in ev if e["event"] == "request"]
    assert [r["step"] for r in reqs] == [0, 8, 16, 24] and [r["frames"] for r in reqs] == [0, 7, 7, 7]
    assert not any("warnings" in e for e in ev if e["event"] == "response")
    assert all(len(inp.history) == inp.step + 1 for inp in pol.inputs)
    got = _levels(pol.inputs[-1].history)
    steps = [r["step"] for r in reqs]
    for prev, step in itertools.pairwise(steps):
        # the request left after j actions: frames up to j are the observations there; a real robot
        # cannot see ahead, so the frames of the actions still to run (and the image) are the
        # frame it saw when it sent the request
        j = max(k for k in range(prev, step) if got[k] == 5 * k)
        assert got[prev + 1: step + 1] == [5 * min(k, j) for k in range(prev + 1, step + 1)], (prev, step, got)


def test_async_sim_trial_renders_every_frame_of_the_tail(tmp_path):
    from test_sim_robot import GridSim, _episode

    from panovln_cli.robot.sim_robot import SimRobot

    plans = [[F] * 8 + [S] * 10] * 3 + [[S] * 18]
    cfg = _cfg("cge.strategy=fixed", "cge.fixed_k=8", "robot.async_min_tail=4", "sim.erp_height=8",
               "robot.sim_forward_speed=10")
    pol = ScriptedPolicy(plans, 0.99)
    robot = SimRobot(GridSim(), cfg, _episode())
    with LiveServer(create_app(pol, cfg)) as srv:
        res = run_trial(robot, cfg, "go", tmp_path, server_url=srv.url, asynchronous=True)
    assert res.reason == "stop" and res.steps == 24
    reqs = [e for e in read_jsonl(tmp_path / "TRIAL.jsonl") if e["event"] == "request"]
    assert [r["frames"] for r in reqs] == [0, 7, 7, 7]
    _check_history(pol, 10)  # GridSim shows 40 x |z|: 10 per forward step, rendered ahead exactly


def test_sim_robot_capture_after_each_renders_each_step_and_restores_state():
    from test_sim_robot import GridSim, _episode

    from panovln_cli.robot.sim_robot import SimRobot

    sim = GridSim()
    robot = SimRobot(sim, _cfg("sim.erp_height=8"), _episode())
    before = sim.get_state()
    frames = robot.capture_after_each(["forward", "forward", "left"])
    assert [int(f[0, 0, 0]) for f in frames] == [10, 20, 20]
    assert sim.get_state() is before
    assert np.array_equal(frames[-1], robot.capture_after(["forward", "forward", "left"]))


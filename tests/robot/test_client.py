"""The trial loop against a live loopback server with a small fake robot."""

from __future__ import annotations

import time

import pytest
from robot_helpers import FakeRobot, LiveServer, ScriptedPolicy

from panovln_cli.config import load_config
from panovln_cli.fileio import read_jsonl
from panovln_cli.metrics.realworld import load_trial
from panovln_cli.robot.client import run_trial
from panovln_cli.robot.server import create_app


def _cfg(*o):
    return load_config(None, list(o)).config


F, L, R, S = 1, 2, 3, 0


def _events(path):
    return list(read_jsonl(path))


def test_sync_trial_log_follows_design_and_metrics_read_it(tmp_path):
    plans = [[F] * 6 + [L] * 12, [F, F, R, F] + [F] * 14, [F, F, S] + [S] * 15]
    cfg = _cfg()
    robot = FakeRobot(step_s=0.01)
    with LiveServer(create_app(ScriptedPolicy(plans, 0.99), cfg)) as srv:
        res = run_trial(robot, cfg, "walk to the door", tmp_path, setting="Hallway", server_url=srv.url,
                        judge=lambda r: (True, 1.5))
    assert res.reason == "stop" and res.stop_called and res.calls == 3
    ev = _events(tmp_path / "TRIAL.jsonl")
    kinds = [e["event"] for e in ev]
    assert kinds[0] == "start" and kinds[-1] == "end"
    assert ev[0]["setting"] == "Hallway" and ev[0]["instruction"] == "walk to the door" and ev[0]["t"] == 0
    assert all(isinstance(e["t"], float) for e in ev) and [e["t"] for e in ev] == sorted(e["t"] for e in ev)
    reqs = [e for e in ev if e["event"] == "request"]
    resps = [e for e in ev if e["event"] == "response"]
    assert [r["call"] for r in reqs] == [0, 1, 2] == [r["call"] for r in resps]
    # CGE with confident plans: everything up to H (or the stop) is executed
    assert [r["executed"] for r in resps] == [18, 18, 3]
    assert [r["step"] for r in reqs] == [0, 18, 36]
    assert len(robot.actions) == 38 and robot.actions[-1] == "forward"
    assert kinds.count("pose") == 39  # start pose + one per executed action
    assert kinds.count("motion_start") == kinds.count("motion_end") == 3
    end = ev[-1]
    assert end["reason"] == "stop" and end["success"] is True and end["ne"] == 1.5
    m = load_trial(tmp_path / "TRIAL.jsonl")
    assert m.Calls == 3 and m.Time > 0 and 0 < m.Wait < 100 and m.Latency is not None
    assert m.setting == "Hallway" and m.success is True and m.distance_m == pytest.approx(25 * 0.25, abs=1e-5)


def test_max_calls_and_timeout(tmp_path):
    cfg = _cfg("robot.max_calls=2")
    with LiveServer(create_app(ScriptedPolicy([[F] * 18], 0.3), cfg)) as srv:
        res = run_trial(FakeRobot(0.001), cfg, "go", tmp_path / "a", server_url=srv.url)
        assert res.reason == "max_calls" and res.calls == 2 and res.steps == 8  # E_min = 4 each
        cfg2 = _cfg("robot.trial_timeout_s=0.2")
        res = run_trial(FakeRobot(0.05), cfg2, "go", tmp_path / "b", server_url=srv.url)
        assert res.reason == "timeout" and res.elapsed_s < 2
    assert _events(tmp_path / "b" / "TRIAL.jsonl")[-1]["reason"] == "timeout"


def test_unreachable_server_aborts_with_log_intact(tmp_path):
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there
    robot = FakeRobot()
    res = run_trial(robot, _cfg("robot.request_timeout_s=1"), "go", tmp_path, server_url=f"http://127.0.0.1:{port}")
    assert res.reason == "abort" and "unreachable" in res.detail and robot.estops == [False]
    ev = _events(tmp_path / "TRIAL.jsonl")
    assert [e["event"] for e in ev] == ["start", "pose", "request", "end"]
    assert load_trial(tmp_path / "TRIAL.jsonl").Calls == 1


class SlowPolicy(ScriptedPolicy):
    def __init__(self, delay_from_call: int, delay_s: float, plans=None):
        super().__init__(plans or [[F] * 18], 0.3)
        self.delay_from_call, self.delay_s = delay_from_call, delay_s

    def plan(self, inp):
        if len(self.inputs) >= self.delay_from_call:
            time.sleep(self.delay_s)
        return super().plan(inp)


def test_slow_server_stops_robot_and_aborts(tmp_path):
    cfg = _cfg("robot.request_timeout_s=0.3")
    robot = FakeRobot(0.001)
    with LiveServer(create_app(SlowPolicy(1, 1.0), cfg)) as srv:
        res = run_trial(robot, cfg, "go", tmp_path, server_url=srv.url)
    assert res.reason == "abort" and "too slow" in res.detail and res.calls == 2
    assert robot.estops == [False] and len(robot.actions) == 4
    ev = _events(tmp_path / "TRIAL.jsonl")
    assert ev[-1]["event"] == "end" and ev[-1]["reason"] == "abort"
    assert sum(e["event"] == "motion_start" for e in ev) == sum(e["event"] == "motion_end" for e in ev)


def test_robot_fault_aborts_with_damp(tmp_path):
    cfg = _cfg()
    robot = FakeRobot(0.001, fail_on_action=2)
    with LiveServer(create_app(ScriptedPolicy([[F] * 18], 0.99), cfg)) as srv:
        res = run_trial(robot, cfg, "go", tmp_path, server_url=srv.url)
    assert res.reason == "abort" and "injected fault" in res.detail and robot.estops == [True]
    assert _events(tmp_path / "TRIAL.jsonl")[-1]["event"] == "end"


def test_server_error_answer_aborts(tmp_path):
    cfg = _cfg()
    with LiveServer(create_app(ScriptedPolicy(fail_on=0), cfg)) as srv:
        res = run_trial(FakeRobot(), cfg, "go", tmp_path, server_url=srv.url)
    assert res.reason == "abort" and "500" in res.detail


def test_async_requests_during_the_tail_and_keeps_moving(tmp_path):
    plans = [[F] * 8 + [S] * 10] * 3 + [[S] * 18]
    # the next request leaves >= 6 actions (0.3 s) before the prefix ends: ample on a loaded CI box
    cfg = _cfg("cge.strategy=fixed", "cge.fixed_k=8", "robot.async_min_tail=6")
    robot_s, robot_a = FakeRobot(0.05), FakeRobot(0.05)
    with LiveServer(create_app(SlowPolicy(0, 0.02, plans), cfg)) as srv:
        res_s = run_trial(robot_s, cfg, "go", tmp_path / "s", server_url=srv.url, asynchronous=False)
    with LiveServer(create_app(SlowPolicy(0, 0.02, plans), cfg)) as srv:
        res_a = run_trial(robot_a, cfg, "go", tmp_path / "a", server_url=srv.url, asynchronous=True)
    for r in (res_s, res_a):
        assert r.reason == "stop" and r.calls == 4 and r.steps == 24
    ev = _events(tmp_path / "a" / "TRIAL.jsonl")
    assert ev[0]["mode"] == "async"
    reqs = [e for e in ev if e["event"] == "request"]
    # the next request is issued for the step the robot will reach, before it gets there
    assert reqs[1]["step"] == 8
    poses_before = [e for e in ev if e["event"] == "pose" and e["t"] < reqs[1]["t"]]
    assert len(poses_before) - 1 < 8
    ms, ma = load_trial(tmp_path / "s" / "TRIAL.jsonl"), load_trial(tmp_path / "a" / "TRIAL.jsonl")
    assert ma.Calls == ms.Calls and robot_a.actions == robot_s.actions
    assert sum(e["event"] == "motion_start" for e in ev) < sum(
        e["event"] == "motion_start" for e in _events(tmp_path / "s" / "TRIAL.jsonl"))


def test_async_failure_of_the_pending_request_stops_before_the_prefix_ends(tmp_path):
    cfg = _cfg("cge.strategy=fixed", "cge.fixed_k=12", "robot.async_min_tail=10")
    robot = FakeRobot(0.05)
    with LiveServer(create_app(ScriptedPolicy([[F] * 18], 0.99, fail_on=1), cfg)) as srv:
        res = run_trial(robot, cfg, "go", tmp_path, server_url=srv.url, asynchronous=True)
    assert res.reason == "abort" and "500" in res.detail
    assert len(robot.actions) < 12  # it did not finish the prefix blind
    assert robot.estops == [False]


def test_wide_camera_frames_are_shrunk_to_the_policy_size_before_sending(tmp_path):
    class WideRobot(FakeRobot):
        def capture(self):
            import numpy as np

            return np.zeros((960, 1920, 3), np.uint8)

    for extra, shape in ((["policy.geometry.encoder=none"], (480, 960, 3)),  # the policy's ERP size
                         ([], (518, 1036, 3))):  # the paper's PanoVGGT input: the encoder gets camera pixels
        cfg = _cfg("robot.max_calls=1", *extra)
        pol = ScriptedPolicy([[F] * 18], 0.3)
        with LiveServer(create_app(pol, cfg)) as srv:
            run_trial(WideRobot(0.001), cfg, "go", tmp_path / str(shape[1]), server_url=srv.url)
        assert pol.inputs[0].observation.shape == shape


def test_abort_keeps_the_error_type(tmp_path):
    """The typed cause travels with the result: no re-typing from the message text."""
    import socket

    from panovln_cli.errors import RobotError, ServerError, ServerUnreachableError

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    url = f"http://127.0.0.1:{s.getsockname()[1]}"
    s.close()
    res = run_trial(FakeRobot(), _cfg("robot.request_timeout_s=1"), "go", tmp_path / "a", server_url=url)
    assert isinstance(res.error, ServerUnreachableError)
    err = res.abort_error(url)
    assert type(err) is ServerUnreachableError and err.exit_code == 1 and err.kind == "server error"
    assert err.what.startswith("the trial was aborted: call 0: policy server unreachable")
    assert "start the policy server first" in err.fix and url in err.fix and err.where == str(res.log_path)

    cfg = _cfg()
    with LiveServer(create_app(ScriptedPolicy(fail_on=0), cfg)) as srv:
        res = run_trial(FakeRobot(), cfg, "go", tmp_path / "b", server_url=srv.url)
    assert type(res.error) is ServerError and res.error.status == 500 and res.error.code == "internal error"
    assert type(res.abort_error(srv.url)) is ServerError
    assert "start the policy server" not in res.abort_error(srv.url).fix

    with LiveServer(create_app(ScriptedPolicy([[F] * 18], 0.99), cfg)) as srv:
        res = run_trial(FakeRobot(0.001, fail_on_action=2), cfg, "go", tmp_path / "c", server_url=srv.url)
    assert isinstance(res.error, RobotError) and type(res.abort_error(srv.url)) is RobotError


def test_a_finished_trial_has_no_abort_error(tmp_path):
    cfg = _cfg()
    with LiveServer(create_app(ScriptedPolicy([[F, S] + [S] * 16], 0.99), cfg)) as srv:
        res = run_trial(FakeRobot(0.001), cfg, "go", tmp_path, server_url=srv.url)
    assert res.reason == "stop" and res.error is None and res.abort_error(srv.url) is None


def test_plan_client_maps_error_answers_to_typed_errors():
    import httpx

    from panovln_cli.errors import ServerError, ServerUnreachableError
    from panovln_cli.robot.plan_client import PlanClient

    def handler(request):
        return httpx.Response(422, json={"error": "invalid request", "detail": "step: must be >= 0"})

    c = PlanClient("http://x", transport=httpx.MockTransport(handler))
    with pytest.raises(ServerError) as ei:
        c.plan(b"jpeg", instruction="go", session="s", reset=True, step=0)
    assert not isinstance(ei.value, ServerUnreachableError)
    assert ei.value.status == 422 and ei.value.code == "invalid request" and "step: must be >= 0" in ei.value.what

    def down(request):
        raise httpx.ConnectError("connection refused")

    c = PlanClient("http://x", transport=httpx.MockTransport(down))
    with pytest.raises(ServerUnreachableError):
        c.health()
    with pytest.raises(ServerUnreachableError):
        c.plan(b"jpeg", instruction="go", session="s", reset=True, step=0)

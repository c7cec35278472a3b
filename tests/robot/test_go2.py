"""Go2 driver against the SDK fake: completion, clamps, resend rate and every watchdog path."""

from __future__ import annotations

import math
import threading
import time

import pytest

from panovln_cli.config import load_config
from panovln_cli.config.sections import robot as robot_section
from panovln_cli.errors import MissingDependencyError, RobotError
from panovln_cli.robot import go2


def _rc(*o):
    return load_config(None, list(o)).config.robot


@pytest.fixture
def driver_factory(fake_sdk, monkeypatch):
    for name in ("ChannelFactoryInitialize", "ChannelSubscriber", "SportClient", "SportModeState_"):
        monkeypatch.setattr(go2, name, None)  # load the fake through the real import paths
    made = []

    def make(*overrides):
        d = go2.Go2Driver(_rc(*overrides))
        made.append(d)
        return d

    yield make, fake_sdk
    for d in made:
        d.close()


def test_paper_constants():
    rc = _rc()
    assert (rc.kp, rc.kd, rc.max_vx, rc.max_vyaw) == (3.0, 0.5, 1.0, 1.2)
    assert (rc.position_tolerance_m, rc.yaw_tolerance_rad) == (0.1, 0.1)
    assert rc.control_hz >= robot_section.MIN_CONTROL_HZ == 10
    assert robot_section.WATCHDOG_REACTION_S == 0.5 and rc.session_history == 100


def test_missing_sdk_is_a_clear_error(monkeypatch):
    import sys

    for name in ("ChannelFactoryInitialize", "ChannelSubscriber", "SportClient", "SportModeState_"):
        monkeypatch.setattr(go2, name, None)
    for mod in [m for m in sys.modules if m.startswith("unitree_sdk2py")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "unitree_sdk2py", None)
    with pytest.raises(MissingDependencyError) as ei:
        go2.load_sdk()
    assert 'pip install "panovln[robot]"' in str(ei.value) and "cyclonedds" in str(ei.value)


def test_connects_with_real_api_names(driver_factory):
    make, fake = driver_factory
    make("robot.dds_domain=0", "robot.network_interface=enp2s0")
    w = fake.world()
    assert w.initialized == (0, "enp2s0")
    assert [c[1] for c in w.calls[:5]] == ["ChannelFactoryInitialize", "SetTimeout", "Init", "SetTimeout", "Init"]
    assert "rt/sportmodestate" in w.subscribers


def test_forward_and_turn_complete_and_chain(driver_factory):
    make, fake = driver_factory
    d = make()
    w = fake.world()
    d.execute("forward")
    (x, y, _), yaw = d.pose()
    assert abs(x - 0.25) < 0.1 and abs(y) < 0.05 and abs(yaw) < 0.1
    for _ in range(2):
        d.execute("forward")
    assert abs(d.pose()[0][0] - 0.75) < 0.1  # residuals carry over: no accumulated shortfall
    for _ in range(3):
        d.execute("left")
    assert abs(go2.wrap(d.pose()[1] - math.pi / 4)) < 0.1
    d.execute("right")
    assert abs(go2.wrap(d.pose()[1] - math.radians(30))) < 0.1
    d.stop_move()
    moves = w.calls_named("Move")
    gaps = [b[0] - a[0] for a, b in zip(moves, moves[1:])]
    assert max(gaps) < 0.1  # Move is resent at >= 10 Hz while an action runs
    assert not w.calls_named("Damp")


def test_velocity_and_yaw_rate_clamps(driver_factory):
    make, fake = driver_factory
    d = make("robot.max_vx=0.3", "robot.max_vyaw=0.4", "robot.kp=10")
    d.execute("forward")
    d.execute("left")
    moves = [c[2] for c in fake.world().calls_named("Move")]
    assert max(abs(m[0]) for m in moves) == pytest.approx(0.3)
    assert max(abs(m[2]) for m in moves) == pytest.approx(0.4)
    assert all(m[1] == 0.0 for m in moves)


def _stop_delay(w, t_fault):
    stops = [c[0] for c in w.calls_named("StopMove") if c[0] >= t_fault]
    damps = [c[0] for c in w.calls_named("Damp") if c[0] >= t_fault]
    return (stops[0] - t_fault if stops else math.inf), (damps[0] - t_fault if damps else math.inf)


def test_watchdog_stale_odometry(driver_factory):
    make, fake = driver_factory
    d = make()
    w = fake.world()
    w.speed_scale = 0.2  # slow robot: the step is still running when odometry freezes
    t_fault = [0.0]

    def freeze():
        time.sleep(0.2)
        t_fault[0] = time.monotonic()
        w.freeze_odometry = True

    threading.Thread(target=freeze).start()
    with pytest.raises(RobotError, match="stale odometry"):
        d.execute("forward")
    stop, damp = _stop_delay(w, t_fault[0])
    assert stop < 0.5 and damp < 0.5
    with pytest.raises(RobotError):  # a faulted driver refuses further motion
        d.execute("forward")


def test_watchdog_step_time_exceeded(driver_factory):
    make, fake = driver_factory
    d = make("robot.step_timeout_s=0.6")
    w = fake.world()
    w.blocked = True  # e.g. pushing against a wall
    t0 = time.monotonic()
    with pytest.raises(RobotError, match="step time exceeded"):
        d.execute("forward")
    stop, damp = _stop_delay(w, t0 + 0.6)
    assert stop < 0.5 and damp < 0.5


def test_watchdog_exception_in_sdk_call(driver_factory):
    make, fake = driver_factory
    d = make()
    w = fake.world()
    w.move_error = RuntimeError("dds write failed")
    t0 = time.monotonic()
    with pytest.raises(RobotError, match="dds write failed"):
        d.execute("left")
    stop, damp = _stop_delay(w, t0)
    assert stop < 0.5 and damp < 0.5


def test_watchdog_stuck_control_loop(driver_factory):
    make, fake = driver_factory
    d = make()
    w = fake.world()
    d.execute("forward")
    w.move_hang_s = 1.5  # Move blocks: only the watchdog thread can stop the robot
    t0 = time.monotonic()
    with pytest.raises(RobotError, match="stalled"):
        d.execute("forward")
    stop, damp = _stop_delay(w, t0)
    assert stop < 0.5 and damp < 0.5


def test_ctrl_c_stops_without_damp(driver_factory):
    make, fake = driver_factory
    d = make()
    w = fake.world()
    w.move_error = KeyboardInterrupt()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        d.execute("forward")
    stop, damp = _stop_delay(w, t0)
    assert stop < 0.5 and damp == math.inf


def test_go2_robot_in_a_trial_loop_aborts_on_fault(driver_factory, tmp_path):
    """The trial loop + Go2Robot: a blocked robot ends the trial with 'abort' and Damp."""
    from robot_helpers import LiveServer, ScriptedPolicy, erp

    from panovln_cli.robot.client import run_trial
    from panovln_cli.robot.server import create_app

    make, fake = driver_factory

    class Cam:
        def read(self):
            return erp(16)

        def close(self):
            pass

    cfg = load_config(None, ["robot.step_timeout_s=1.2"]).config
    robot = go2.Go2Robot(cfg, camera=Cam(), driver=make("robot.step_timeout_s=1.2"))
    w = fake.world()
    with LiveServer(create_app(ScriptedPolicy([[1] * 18], 0.99), cfg)) as srv:
        def block():
            time.sleep(1.5)
            w.blocked = True

        threading.Thread(target=block).start()
        res = run_trial(robot, cfg, "go", tmp_path, server_url=srv.url)
    robot.close()
    assert res.reason == "abort" and "step time exceeded" in res.detail
    assert w.calls_named("Damp") and res.steps >= 1


def test_fault_stop_within_half_a_second_when_the_sport_service_does_not_answer(driver_factory, caplog):
    """StopMove/Damp wait for a reply up to SetTimeout in the real client; the stop path must not."""
    make, fake = driver_factory
    d = make("robot.sdk_timeout_s=3")  # the motion client's long reply timeout
    w = fake.world()
    assert [c[2] for c in w.calls_named("SetTimeout")] == [(3.0,), (0.2,)]  # motion client, stop client
    w.service_unresponsive = True  # every _Call blocks for its client's timeout, then returns 3104
    t0 = time.monotonic()
    with caplog.at_level("ERROR", logger="panovln_cli.robot.go2"):
        d.fault_stop("injected")
    stop, damp = _stop_delay(w, t0)
    assert stop < 0.5 and damp < 0.5  # the documented promise: both requests sent within 0.5 s
    assert "StopMove returned code 3104" in caplog.text and "Damp returned code 3104" in caplog.text


def test_non_zero_stop_codes_are_logged(driver_factory, caplog):
    make, fake = driver_factory
    d = make()
    fake.world().reply_code = 3202  # RPC_ERR_SERVER_INTERNAL
    with caplog.at_level("ERROR", logger="panovln_cli.robot.go2"):
        d.stop_move()
    assert "StopMove returned code 3202" in caplog.text

"""Live Rerun recordings of robot trials (``robot.trial_rerun``, ``serve-robot --sim/--go2 --rerun``),
read back with the Rerun SDK and checked against the trial's DESIGN §4.4 log."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from robot_helpers import FakeRobot, LiveServer, ScriptedPolicy

from panovln_cli.cli import main
from panovln_cli.config import load_config
from panovln_cli.fileio import read_jsonl
from panovln_cli.robot.client import run_trial
from panovln_cli.robot.server import create_app
from panovln_cli.robot.trial_rerun import open_trial_recording
from rerun_helpers import load_rrd, scalars

pytest.importorskip("rerun")

F, L, R, S = 1, 2, 3, 0


def _check_against_log(rrd, trial_jsonl):
    ents = load_rrd(rrd)
    ev = list(read_jsonl(trial_jsonl))
    reqs = [e for e in ev if e["event"] == "request"]
    resps = [e for e in ev if e["event"] == "response"]
    steps = ev[-1]["steps"]
    # every JPEG sent: each request's image at its step, its history frames (if any) just before
    sent = sorted(r["step"] - k for r in reqs for k in range(r.get("frames", 0) + 1))
    assert ents["erp/rgb"].steps == sent
    assert ents["plan/actions"].steps == [r["step"] for r in reqs]
    assert scalars(ents["plan/executed"]) == [r["executed"] for r in resps]
    mean_u = [sum(r["uncertainty"]) / len(r["uncertainty"]) for r in resps]
    assert scalars(ents["plan/uncertainty_mean"]) == pytest.approx(mean_u, abs=1e-5)
    assert ents["agent/action"].steps == list(range(steps))
    assert ents["map/agent"].steps == list(range(steps + 1))  # start pose + one per executed action
    assert ents["trial/events"].steps == [0, steps]
    assert "trial_time" in ents["map/agent"].timelines
    last = ents["trial/events"].values["text"][-1]
    assert "ended: " + ev[-1]["reason"] in (last[0] if isinstance(last, list) else last)
    return ents, ev


@pytest.mark.parametrize("asynchronous", [False, True])
def test_wrapped_trial_loop_records_frames_plans_and_poses(tmp_path, asynchronous):
    plans = [[F] * 6 + [L] * 12, [F, F, R, F] + [F] * 14, [F, F, S] + [S] * 15]
    cfg = load_config(None, []).config
    robot = FakeRobot(step_s=0.01)
    rec = open_trial_recording(tmp_path / "t.rrd", instruction="walk to the door", up="y")
    with LiveServer(create_app(ScriptedPolicy(plans, 0.99), cfg)) as srv:
        from panovln_cli.robot.plan_client import PlanClient

        client = PlanClient(srv.url)
        rrobot, rclient = rec.wrap(robot, client)
        res = run_trial(rrobot, cfg, "walk to the door", tmp_path, server_url=srv.url, client=rclient,
                        asynchronous=asynchronous)
        client.close()
    rec.end(res)
    assert res.reason == "stop" and res.calls == 3 and robot.actions  # the wrapped robot really moved
    ents, _ = _check_against_log(tmp_path / "t.rrd", tmp_path / "TRIAL.jsonl")
    assert ents["instruction"].static
    assert "map/walkable" not in ents  # no simulator map: odometry plane
    # the last pose on the ground plane is the robot's (x, z)
    assert ents["map/agent"].values["positions"][-1][0] == pytest.approx([robot.x, robot.z], abs=1e-6)


def test_recording_failure_never_stops_the_trial(tmp_path):
    cfg = load_config(None, []).config
    rec = open_trial_recording(tmp_path / "t.rrd", instruction="go")

    def boom(*a, **k):
        raise OSError("disk full")

    rec.recorder.log_pose = boom
    robot = FakeRobot(step_s=0.001)
    with LiveServer(create_app(ScriptedPolicy([[F, F, S] + [S] * 15]), cfg)) as srv:
        from panovln_cli.robot.plan_client import PlanClient

        client = PlanClient(srv.url)
        rrobot, rclient = rec.wrap(robot, client)
        res = run_trial(rrobot, cfg, "go", tmp_path, client=rclient)
        client.close()
    rec.end(res)
    assert res.reason == "stop" and robot.actions == ["forward", "forward"]


def test_rerun_with_server_mode_is_a_usage_error(capsys):
    assert main(["serve-robot", "--server", "--policy", "forward", "--rerun", "x.rrd"]) == 2
    assert "--go2 or --sim" in capsys.readouterr().err


def test_sim_rerun_without_the_sdk_is_exit_2(tmp_path, monkeypatch, capsys):
    for mod in [m for m in sys.modules if m == "rerun" or m.startswith("rerun.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "rerun", None)
    out = tmp_path / "trial"
    code = main(["serve-robot", "--sim", "--episode", "0", "--out", str(out), "--rerun", str(tmp_path / "t.rrd")])
    assert code == 2
    assert 'pip install "panovln[rerun]"' in capsys.readouterr().err
    assert not out.exists()  # refused before the run directory was made


@pytest.mark.slow
def test_serve_robot_sim_rerun_writes_a_loadable_recording(tmp_path, run_cli):
    """A real simulated trial (synthetic benchmark, mesh simulator) against the oracle server."""
    pytest.importorskip("embreex")
    from panovln_cli.bench import load_episodes
    from panovln_cli.robot.launch import build_server_app

    sets = [f"bench.synthetic_dir={tmp_path / 'bench'}", "bench.houses_train=1", "bench.houses_val_unseen=1",
            "bench.episodes_per_house=2", "bench.val_seen_per_house=0", "robot.sim_forward_speed=5.0",
            "robot.sim_turn_rate=10.0", "robot.request_timeout_s=30"]
    cfg = load_config("base/cpu", sets).config
    episodes, _ = load_episodes(cfg)
    ep = episodes[0]
    app, _ = build_server_app(cfg.model_copy(update={"policy": cfg.policy.model_copy(update={"name": "oracle"})}),
                              str(ep.episode_id))
    out, rrd = tmp_path / "trial", tmp_path / "trial.rrd"
    with LiveServer(app) as srv:
        code = run_cli("serve-robot", "--sim", "--episode", str(ep.episode_id), "--server-url", srv.url,
                       "--out", str(out), "--rerun", str(rrd), "-c", "base/cpu",
                       *[a for s in sets for a in ("--set", s)])
    assert code == 0
    ents, ev = _check_against_log(rrd, out / "TRIAL.jsonl")
    assert ev[-1]["reason"] == "stop"
    for e in ("map/walkable", "map/reference", "map/goal", "instruction"):
        assert ents[e].static, e
    # poses are on the scene's map: inside its grid
    from panovln_cli.sim.base import build_simulator

    sim = build_simulator(cfg.sim, str(tmp_path / "bench" / "scenes"))
    sim.load_scene(ep.scene_id)
    rows, cols = sim.topdown_map().mask.shape
    sim.close()
    for row in ents["map/agent"].values["positions"]:
        c, r = row[0]
        assert 0 <= c < cols and 0 <= r < rows


def test_go2_trial_rerun_records_odometry_plane(fake_sdk, monkeypatch, tmp_path):
    """``run_go2_trial(rerun=…)`` with the real Go2Robot over the SDK fake: poses in the z-up odometry plane."""
    from robot_helpers import erp

    from panovln_cli.robot import go2
    from panovln_cli.robot.launch import run_go2_trial

    for name in ("ChannelFactoryInitialize", "ChannelSubscriber", "SportClient", "SportModeState_"):
        monkeypatch.setattr(go2, name, None)  # load the fake through the real import paths

    class Cam:
        def read(self):
            return erp(16)

        def close(self):
            pass

    real = go2.Go2Robot
    monkeypatch.setattr(go2, "Go2Robot", lambda cfg: real(cfg, camera=Cam()))
    cfg = load_config(None, []).config
    with LiveServer(create_app(ScriptedPolicy([[F, L, F, S] + [S] * 14], 0.99), cfg)) as srv:
        res = run_go2_trial(cfg, "go to the door", tmp_path, server_url=srv.url, success=True, ne=0.5,
                            rerun=tmp_path / "go2.rrd")
    assert res.reason == "stop" and res.steps == 3
    ents, ev = _check_against_log(tmp_path / "go2.rrd", tmp_path / "TRIAL.jsonl")
    poses = [e["position"] for e in ev if e["event"] == "pose"]
    got = np.array([row[0] for row in ents["map/agent"].values["positions"]])
    assert got == pytest.approx(np.array([[p[0], p[1]] for p in poses]), abs=1e-5)  # (x, y): z is up on the Go2
    assert "map/walkable" not in ents and ents["instruction"].static

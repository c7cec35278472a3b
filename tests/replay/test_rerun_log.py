"""``replay.rerun_log`` and ``panovln replay RUN --episode ID --rerun FILE.rrd``: recordings written
from a hand-made run and read back with the Rerun SDK."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from replay_fakes import FakeSim, make_record, make_run

from panovln_cli.cli import main
from panovln_cli.replay.episode import replay_episode
from panovln_cli.sim.base import Observation
from rerun_helpers import load_rrd, scalars

pytest.importorskip("rerun")

PER_STEP = ["erp/rgb", "erp/depth", "map/agent", "map/agent/heading", "agent/geodesic_to_goal"]
STATIC = ["instruction", "map/walkable", "map/reference", "map/goal", "map/goal/success"]
PER_CALL = ["plan/actions", "plan/uncertainty", "plan/uncertainty_mean", "plan/uncertainty_max", "plan/executed",
            "plan/latency_s"]


class DepthSim(FakeSim):
    """FakeSim with a depth channel: 2 m + 0.1 m per position index, no hit (inf) on the top row."""

    def render_erp(self, height=None, *, depth=True, state=None):
        obs = super().render_erp(height, depth=depth, state=state)
        if not depth:
            return obs
        d = np.full(obs.rgb.shape[:2], 2.0 + 0.1 * self.renders, np.float32)
        d[0] = np.inf
        return Observation(obs.rgb, d, "erp")


@pytest.fixture
def fake_mesh(monkeypatch):
    from panovln_cli.sim import base

    monkeypatch.setitem(base.BACKENDS._entries, "mesh", DepthSim)


def test_episode_recording_has_every_step_and_plan(tmp_path):
    run = make_run(tmp_path / "run")
    rec = make_record()
    n = len(rec["positions"])
    sim = DepthSim()
    res = replay_episode(run, "7", tmp_path / "out", sim=sim, erp_height=32, rerun=tmp_path / "ep.rrd")
    assert res["rerun"] == tmp_path / "ep.rrd" and res["rerun_steps"] == n
    assert res["topdown"].is_file()  # the figures are still written

    ents = load_rrd(tmp_path / "ep.rrd")
    for e in PER_STEP:
        assert ents[e].steps == list(range(n)), e
    assert ents["map/path"].steps == list(range(1, n))  # a path needs two positions
    assert ents["agent/action"].steps == list(range(len(rec["actions"])))
    for e in STATIC:
        assert ents[e].static and not ents[e].steps, e
    call_steps = [p["step"] for p in rec["plans"]]
    for e in PER_CALL:
        assert ents[e].steps == call_steps, e
    assert scalars(ents["plan/uncertainty_mean"]) == pytest.approx([np.mean(p["uncertainty"]) for p in rec["plans"]])
    assert scalars(ents["plan/executed"]) == [p["executed"] for p in rec["plans"]]
    assert scalars(ents["agent/geodesic_to_goal"]) == pytest.approx(rec["geodesic_to_goal"])


def test_agent_is_drawn_in_map_cells(tmp_path):
    run = make_run(tmp_path / "run")
    replay_episode(run, "7", tmp_path / "out", sim=FakeSim(), erp_height=16, rerun=tmp_path / "ep.rrd")
    ents = load_rrd(tmp_path / "ep.rrd")
    assert "erp/depth" not in ents  # FakeSim renders no depth
    tdmap = FakeSim().topdown_map()
    want = tdmap.to_pixel(np.asarray(make_record()["positions"]))
    got = np.array([row[0] for row in ents["map/agent"].values["positions"]])
    assert got == pytest.approx(want, abs=1e-4)
    # the walkable layer is the map itself: one pixel per cell
    walk = ents["map/walkable"].values
    assert walk and "buffer" in walk
    # heading: the record first moves along +X (heading -90°), the arrow points +col
    v0 = np.asarray(ents["map/agent/heading"].values["vectors"][0][0])
    assert v0[0] > 0 and abs(v0[1]) < 1e-3 * abs(v0[0]) + 1e-6


def test_recorder_ground_plane_and_threads(tmp_path):
    import threading

    from panovln_cli.replay.rerun_log import GroundPlane, RerunRecorder

    with RerunRecorder(tmp_path / "t.rrd", plane=GroundPlane("z"), live=True) as r:
        r.log_pose(0, [0.0, 0.0, 0.3], 0.0)

        def plans(k0):
            for k in range(k0, k0 + 20, 2):
                r.log_plan(k, ["forward", "left", "stop"], [0.1, 0.2, 0.3], 2, call=k)

        ts = [threading.Thread(target=plans, args=(i,)) for i in (0, 1)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        r.log_pose(1, [1.0, 2.0, 0.3], math.pi / 2)
    ents = load_rrd(tmp_path / "t.rrd")
    assert ents["plan/actions"].steps == list(range(20))
    assert ents["map/agent"].values["positions"][-1][0] == pytest.approx([1.0, 2.0])  # (x, y) of z-up odometry
    assert ents["map/agent/heading"].values["vectors"][-1][0] == pytest.approx([0.0, 0.6], abs=1e-6)  # yaw 90°: +y
    assert ents["map/path"].steps == [1]


def test_cli_rerun_writes_a_loadable_recording(tmp_path, fake_mesh, capsys):
    run = make_run(tmp_path / "run")
    out, rrd = tmp_path / "out", tmp_path / "rec" / "ep7.rrd"
    code = main(["replay", str(run), "--episode", "7", "--rerun", str(rrd), "--out", str(out),
                 "--set", "replay.erp_height=32", "--set", "replay.dpi=50", "--scenes-dir", str(tmp_path)])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert str(rrd) in cap.out and "Rerun recording of 43 steps" in cap.err + cap.out
    ents = load_rrd(rrd)
    assert ents["erp/rgb"].steps == list(range(len(make_record()["positions"])))
    assert ents["erp/depth"].steps == ents["erp/rgb"].steps


def test_cli_rerun_needs_episode(tmp_path, capsys):
    assert main(["replay", "--plot", "turns", "x.json", "--rerun", str(tmp_path / "a.rrd")]) == 2
    assert "--rerun records one replayed episode" in capsys.readouterr().err


def test_missing_rerun_sdk_is_exit_2_with_install_hint(tmp_path, fake_mesh, monkeypatch, capsys):
    for mod in [m for m in sys.modules if m == "rerun" or m.startswith("rerun.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "rerun", None)  # import rerun -> ImportError
    run = make_run(tmp_path / "run")
    out = tmp_path / "out"
    code = main(["replay", str(run), "--episode", "7", "--rerun", str(tmp_path / "ep.rrd"), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert "rerun-sdk" in err and 'pip install "panovln[rerun]"' in err
    assert not (tmp_path / "ep.rrd").exists() and not out.exists()  # failed before any rendering

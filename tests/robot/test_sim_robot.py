"""Simulated robot and the simulator-tracked oracle adapter, on a tiny fake simulator."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from panovln_cli.bench.format import Episode, Goal
from panovln_cli.config import load_config
from panovln_cli.erp import heading_to_quat
from panovln_cli.policy.base import ListHistory, PolicyInput, one_hot_plan
from panovln_cli.robot.sim_robot import SimRobot
from panovln_cli.robot.tracked_policy import SimTrackedPolicy
from panovln_cli.sim.base import AgentState, Observation, StepResult


class GridSim:
    """Open plane: forward 0.25 m along the heading, turns 15°; the ERP encodes x in its pixels."""

    name = "grid"

    def __init__(self):
        self._scene = None
        self.state = AgentState.from_heading([0, 0, 0], 0.0)
        self.renders = 0

    @property
    def scene_id(self):
        return self._scene

    def load_scene(self, s):
        self._scene = s

    def reset(self, p, r):
        self.state = AgentState(np.asarray(p, float), np.asarray(r, float))
        return self.state

    def step(self, a):
        p, h = self.state.position.copy(), self.state.heading
        if a == 1:
            p += 0.25 * np.array([-math.sin(h), 0, -math.cos(h)])
        elif a in (2, 3):
            h += math.radians(15) * (1 if a == 2 else -1)
        self.state = AgentState.from_heading(p, h)
        return StepResult(self.state)

    def get_state(self):
        return self.state

    def set_state(self, s):
        self.state = s

    def render_erp(self, height=None, *, depth=True, state=None):
        self.renders += 1
        img = np.zeros((height, 2 * height, 3), np.uint8)
        img[..., 0] = int(abs(self.state.position[2]) * 40) % 256
        return Observation(img)

    def geodesic_distance(self, a, b):
        b = np.atleast_2d(b)
        return float(np.min(np.linalg.norm(b - np.asarray(a), axis=1)))

    def close(self):
        pass


def _episode():
    return Episode("7", "plane", np.zeros(3), heading_to_quat(0.0), [Goal(np.array([0.0, 0.0, -2.0]))], "go ahead")


def test_motion_timing_pose_and_outcome():
    cfg = load_config(None, ["robot.sim_forward_speed=5", "robot.sim_turn_rate=2.618", "sim.erp_height=8"]).config
    robot = SimRobot(GridSim(), cfg, _episode())
    t0 = time.perf_counter()
    robot.execute("forward")
    robot.execute("left")
    dt = time.perf_counter() - t0
    assert dt == pytest.approx(0.05 + 0.1, abs=0.06)
    pos, yaw = robot.pose()
    assert pos[2] == pytest.approx(-0.25) and yaw == pytest.approx(math.radians(15))
    assert robot.capture().shape == (8, 16, 3)
    succ, ne = robot.outcome(stop_called=True)
    assert ne == pytest.approx(1.75, abs=1e-6) and succ is True  # within 3 m
    assert robot.outcome(stop_called=False)[0] is False


def test_capture_after_renders_the_future_pose_and_restores_state():
    cfg = load_config(None, ["sim.erp_height=8"]).config
    sim = GridSim()
    robot = SimRobot(sim, cfg, _episode())
    before = sim.get_state()
    img = robot.capture_after(["forward"] * 4)
    assert img[0, 0, 0] == 40  # rendered at z = -1.0
    assert sim.get_state() is before


class RecordingOracle:
    name = "oracle"
    horizon = 6
    needs_observation = False

    def __init__(self):
        self.states = []

    def reset(self, episode=None, sim=None):
        self.sim = sim

    def plan(self, inp):
        self.states.append(inp.state)
        return one_hot_plan([1] * 6, 1.0)


def test_tracked_policy_dead_reckons_executed_actions():
    inner = RecordingOracle()
    pol = SimTrackedPolicy(inner, GridSim(), _episode())
    pol.reset()
    img = np.zeros((8, 16, 3), np.uint8)
    h = ListHistory([img])
    pol.plan(PolicyInput("go", 0, img, h))
    pol.plan(PolicyInput("go", 4, img, h))  # the robot executed 4 of the 6 forwards
    pol.plan(PolicyInput("go", 10, img, h))  # then all 6
    zs = [s.position[2] for s in inner.states]
    assert zs == pytest.approx([0.0, -1.0, -2.5])
    with pytest.raises(ValueError):
        pol.plan(PolicyInput("go", 30, img, h))  # cannot have executed more than was planned

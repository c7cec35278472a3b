"""A corridor simulator for label tests (goal-room and stop-region labels), with the simulator API the
labellers use: ``load_scene``, ``reset``, ``step``, ``set_state``, ``geodesic_distance(a, b) -> float`` (m)."""

from __future__ import annotations

import numpy as np

from panovln_cli.actions import FORWARD
from panovln_cli.sim.base import AgentState, StepResult


class LineSim:
    """A corridor along -Z: forward moves 0.25 m, turns change the heading only; the geodesic distance is the
    distance along the corridor."""

    scene_id = "s.glb"

    def __init__(self):
        self.pos, self.heading = np.zeros(3), 0.0

    def load_scene(self, scene_id):
        self.scene_id = scene_id

    def reset(self, position, rotation):
        self.pos, self.heading = np.asarray(position, float).copy(), 0.0
        return AgentState.from_heading(self.pos.copy(), self.heading)

    def set_state(self, state):
        pass

    def step(self, a):
        if a == FORWARD:
            self.pos = self.pos + np.array([0.0, 0.0, -0.25])
        return StepResult(AgentState.from_heading(self.pos.copy(), self.heading), collided=False)

    def geodesic_distance(self, a, b):
        return float(abs(np.asarray(a, float)[2] - np.asarray(b, float)[2]))


class LineSims:
    """Stands in for ``sim.base.SimulatorPerScenesDir``: a LineSim per request; ``opened`` lists the
    scenes folders asked for (reset it in the test)."""

    opened: list = []

    def __init__(self, sim_cfg):
        pass

    def get(self, scenes_dir):
        LineSims.opened.append(scenes_dir)
        return LineSim()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        pass

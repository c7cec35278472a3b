"""A simulated robot over any ``Simulator`` (the embedded mesh one by default): the camera image is
the ERP rendered at the current pose, motion takes real time (``robot.sim_forward_speed``,
``robot.sim_turn_rate``), so whole trials, their logs and their metrics run without hardware."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..actions import ACTION_IDS
from ..errors import RobotError


class SimRobot:
    name = "sim"
    simulated = True

    def __init__(self, sim: Any, cfg: Any, episode: Any = None, *, sleep: Callable[[float], None] = time.sleep,
                 erp_height: int | None = None):
        self.sim = sim
        self.cfg = cfg
        self.episode = episode
        self._sleep = sleep
        self.erp_height = int(erp_height or cfg.sim.erp_height)
        rc = cfg.robot
        self.forward_s = float(cfg.sim.forward_step_m) / rc.sim_forward_speed
        self.turn_s = math.radians(float(cfg.sim.turn_angle_deg)) / rc.sim_turn_rate
        self.executed: list[int] = []
        self.stops = 0
        if episode is not None:
            if sim.scene_id != episode.scene_id:
                sim.load_scene(episode.scene_id)
            sim.reset(episode.start_position, episode.start_rotation)

    def action_duration(self, action: str) -> float:
        return self.forward_s if action == "forward" else self.turn_s

    def capture(self) -> np.ndarray:
        return self.sim.render_erp(self.erp_height, depth=False).rgb

    def capture_after(self, remaining: list[str]) -> np.ndarray:
        """The ERP at the pose the robot will reach after ``remaining`` (for --async)."""
        saved = self.sim.get_state()
        try:
            for a in remaining:
                if a != "stop":
                    self.sim.step(ACTION_IDS[a])
            return self.sim.render_erp(self.erp_height, depth=False).rgb
        finally:
            self.sim.set_state(saved)

    def capture_after_each(self, remaining: list[str]) -> list[np.ndarray]:
        """The ERPs after each action of ``remaining`` (--async: the request's ``frames`` for the actions
        still to run, then its image); the robot's own state is left as it was."""
        saved = self.sim.get_state()
        out = []
        try:
            for a in remaining:
                if a != "stop":
                    self.sim.step(ACTION_IDS[a])
                out.append(self.sim.render_erp(self.erp_height, depth=False).rgb)
            return out
        finally:
            self.sim.set_state(saved)

    def pose(self) -> tuple[list[float], float]:
        st = self.sim.get_state()
        return [float(v) for v in st.position], float(st.heading)

    def execute(self, action: str) -> None:
        if action not in ("forward", "left", "right"):
            raise RobotError(f"the robot cannot execute {action!r}", fix="send forward, left or right")
        t0 = time.perf_counter()
        self.sim.step(ACTION_IDS[action])
        self.executed.append(ACTION_IDS[action])
        rest = self.action_duration(action) - (time.perf_counter() - t0)
        if rest > 0:
            self._sleep(rest)

    def halt(self) -> None:
        self.stops += 1

    def emergency_stop(self, fault: bool = True) -> None:
        self.stops += 1

    def outcome(self, stop_called: bool) -> tuple[bool | None, float | None]:
        """(success, ne) from the simulator: the operator's judgement, automated."""
        if self.episode is None:
            return None, None
        pos = self.sim.get_state().position
        ne = float(self.sim.geodesic_distance(pos, [g.position for g in self.episode.goals]))
        return bool(stop_called and ne < self.cfg.eval.success_distance_m), ne

    def close(self) -> None:
        pass



"""What the trial loop drives: the :class:`Robot` protocol (Go2 driver or simulated robot).
The trial log it writes is :mod:`panovln_cli.trial_log`."""

from __future__ import annotations

from typing import Protocol

import numpy as np


class Robot(Protocol):
    """What the trial loop drives: the Go2 (``go2.Go2Robot``) or the simulated robot."""

    name: str

    def capture(self) -> np.ndarray:
        """A fresh RGB ERP (W = 2H) from the current pose."""

    def pose(self) -> tuple[list[float], float]:
        """Position [x, y, z] (metres) and yaw (rad, counter-clockwise)."""

    def execute(self, action: str) -> None:
        """Carry out one of forward/left/right completely (blocks); raises RobotError on a fault."""

    def halt(self) -> None:
        """End a motion segment: the robot stands still (Go2: StopMove)."""

    def emergency_stop(self, fault: bool = True) -> None:
        """Stop now (Go2: StopMove, and Damp on a fault); never raises."""

    def close(self) -> None: ...

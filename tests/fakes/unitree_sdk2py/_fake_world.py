"""The simulated Go2 behind the fake SDK: kinematics, odometry publishing, fault injection, call log."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

MOVE_LASTS_S = 1.0  # the real Move is fire-and-forget and holds for about a second
VELOCITY_LAG_S = 0.08  # first-order response of the body velocity to a command
PHYSICS_HZ = 200.0
PUBLISH_HZ = 100.0


class FakeWorld:
    def __init__(self) -> None:
        self.lock = threading.RLock()
        self.x = self.y = self.z = 0.0
        self.yaw = 0.0
        self.vx = self.vy = self.vyaw = 0.0  # actual body velocities
        self.cmd = (0.0, 0.0, 0.0)
        self.cmd_until = 0.0
        self.damped = False
        self.calls: list[tuple[float, str, tuple]] = []
        self.subscribers: dict[str, list[Callable[[Any], None]]] = {}
        self.initialized: tuple | None = None
        # fault injection
        self.freeze_odometry = False  # stop publishing rt/sportmodestate
        self.blocked = False  # something holds the robot: it does not move
        self.move_error: Exception | None = None  # Move raises this
        self.move_hang_s = 0.0  # Move blocks this long (a stuck DDS write)
        self.speed_scale = 1.0  # < 1: the robot under-delivers commanded speed
        self.service_unresponsive = False  # the sport service never replies: _Call waits its SetTimeout
        self.reply_code = 0  # the code an answered StopMove / Damp returns
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -------------------------------------------------------------- lifecycle
    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="fake-go2", daemon=True)
            self._thread.start()

    def shutdown(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)

    def record(self, name: str, *args: Any) -> None:
        with self.lock:
            self.calls.append((time.monotonic(), name, args))

    def calls_named(self, name: str) -> list[tuple[float, str, tuple]]:
        with self.lock:
            return [c for c in self.calls if c[1] == name]

    # -------------------------------------------------------------- commands
    def move(self, vx: float, vy: float, vyaw: float) -> None:
        with self.lock:
            if self.damped:
                return
            self.cmd = (float(vx), float(vy), float(vyaw))
            self.cmd_until = time.monotonic() + MOVE_LASTS_S

    def stop_move(self) -> None:
        with self.lock:
            self.cmd = (0.0, 0.0, 0.0)
            self.cmd_until = 0.0

    def damp(self) -> None:
        with self.lock:
            self.stop_move()
            self.damped = True

    # -------------------------------------------------------------- physics
    def _run(self) -> None:
        from .idl.unitree_go.msg.dds_ import IMUState_, SportModeState_

        dt = 1.0 / PHYSICS_HZ
        last_pub = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            with self.lock:
                cmd = self.cmd if now < self.cmd_until and not self.damped else (0.0, 0.0, 0.0)
                if self.blocked:
                    cmd = (0.0, 0.0, 0.0)
                a = min(1.0, dt / VELOCITY_LAG_S)
                s = self.speed_scale
                self.vx += a * (s * cmd[0] - self.vx)
                self.vy += a * (s * cmd[1] - self.vy)
                self.vyaw += a * (s * cmd[2] - self.vyaw)
                c, sn = math.cos(self.yaw), math.sin(self.yaw)
                self.x += (self.vx * c - self.vy * sn) * dt
                self.y += (self.vx * sn + self.vy * c) * dt
                self.yaw = math.atan2(math.sin(self.yaw + self.vyaw * dt), math.cos(self.yaw + self.vyaw * dt))
                publish = (now - last_pub) >= 1.0 / PUBLISH_HZ and not self.freeze_odometry
                if publish:
                    last_pub = now
                    msg = SportModeState_()
                    msg.position = [self.x, self.y, self.z]
                    msg.velocity = [self.vx, self.vy, 0.0]
                    msg.yaw_speed = self.vyaw
                    msg.imu_state = IMUState_(rpy=[0.0, 0.0, self.yaw])
                    handlers = list(self.subscribers.get("rt/sportmodestate", []))
            if publish:
                for h in handlers:
                    h(msg)
            self._stop.wait(dt)


WORLD = FakeWorld()


def world() -> FakeWorld:
    return WORLD


def reset_world() -> FakeWorld:
    """Stop the current fake robot and start from a fresh one (tests call this between cases)."""
    global WORLD
    WORLD.shutdown()
    WORLD = FakeWorld()
    return WORLD

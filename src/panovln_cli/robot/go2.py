"""Unitree Go2 driver through ``unitree_sdk2py`` (PyPI ``unitree-sdk2``, extra ``robot``).

Each 0.25 m / 15° action is executed closed-loop on odometry (``rt/sportmodestate``: ``position``,
``imu_state.rpy[2]``) with a PD controller that resends ``Move(vx, vy, vyaw)`` at ``control_hz``
(>= 10 Hz; one Move lasts ~1 s). Targets chain on an ideal reference pose, so the residual of one
action (it is done within 0.1 m / 0.1 rad) carries into the next instead of accumulating.

Safety: stale odometry, an exceeded step time, an exception (or an SDK call that hangs) ->
``StopMove`` and ``Damp`` within 0.5 s, by the control loop or, if that is stuck, the watchdog
thread; Ctrl-C -> ``StopMove``. ``StopMove`` and ``Damp`` wait for the sport service's reply up to
the client's ``SetTimeout`` (``robot.sdk_timeout_s``, 10 s), so the stop path has its own
``SportClient`` with ``robot.stop_timeout_s`` (0.2 s): both requests go out within 0.5 s even when
the service does not answer; non-zero return codes are logged. The SDK is imported into the module-level names below on first
use, so tests substitute a fake package that mirrors its API (``tests/fakes/unitree_sdk2py``).
"""

from __future__ import annotations

import logging
import math
import threading
import time
from typing import Any

from ..actions import FORWARD_STEP_M, TURN_ANGLE_DEG
from ..errors import MissingDependencyError, RobotError

log = logging.getLogger(__name__)

ChannelFactoryInitialize: Any = None
ChannelSubscriber: Any = None
SportClient: Any = None
SportModeState_: Any = None
ODOMETRY_TOPIC = "rt/sportmodestate"
RPC_ERR_CLIENT_API_TIMEOUT = 3104  # unitree_sdk2py/rpc/internal.py: no reply within the client's timeout
INSTALL_HINT = ('pip install "panovln[robot]"  (unitree-sdk2 needs cyclonedds==0.10.2, whose wheels exist only '
                "for Python <= 3.10 on x86-64; elsewhere build Cyclone DDS 0.10.x from source and set "
                "CYCLONEDDS_HOME before installing)")


def load_sdk() -> None:
    """Fill the module-level SDK names (those not already substituted)."""
    global ChannelFactoryInitialize, ChannelSubscriber, SportClient, SportModeState_
    try:
        if ChannelFactoryInitialize is None or ChannelSubscriber is None:
            from unitree_sdk2py.core.channel import ChannelFactoryInitialize as _cfi
            from unitree_sdk2py.core.channel import ChannelSubscriber as _cs

            ChannelFactoryInitialize = ChannelFactoryInitialize or _cfi
            ChannelSubscriber = ChannelSubscriber or _cs
        if SportClient is None:
            from unitree_sdk2py.go2.sport.sport_client import SportClient as _sc

            SportClient = _sc
        if SportModeState_ is None:
            from unitree_sdk2py.idl.unitree_go.msg.dds_ import SportModeState_ as _sms

            SportModeState_ = _sms
    except ImportError as exc:
        missing = getattr(exc, "name", None) or "unitree_sdk2py"
        pkg = "cyclonedds" if missing.startswith("cyclonedds") else "unitree_sdk2py"
        raise MissingDependencyError(pkg, install=INSTALL_HINT, purpose="driving a Unitree Go2") from exc


def wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def clamp(v: float, limit: float) -> float:
    return max(-limit, min(limit, v))


class Odometry:
    """Latest pose from ``rt/sportmodestate`` with its receipt time (thread-safe)."""

    def __init__(self, clock: Any = time.monotonic):
        self._lock = threading.Lock()
        self._clock = clock
        self.x = self.y = self.z = self.yaw = 0.0
        self.stamp: float | None = None
        self.count = 0

    def handler(self, msg: Any) -> None:
        p = msg.position
        yaw = float(msg.imu_state.rpy[2])
        with self._lock:
            self.x, self.y, self.z, self.yaw = float(p[0]), float(p[1]), float(p[2]), yaw
            self.stamp = self._clock()
            self.count += 1

    def latest(self) -> tuple[float, float, float, float, float]:
        """(x, y, z, yaw, age_s); age is inf before the first message."""
        with self._lock:
            age = math.inf if self.stamp is None else self._clock() - self.stamp
            return self.x, self.y, self.z, self.yaw, age


class Go2Driver:
    """Closed-loop execution of forward/left/right on a Go2 with a watchdog."""

    def __init__(self, rc: Any, *, first_odometry_timeout_s: float = 3.0):
        load_sdk()
        self.rc = rc
        self.period = 1.0 / rc.control_hz
        self._fault: str | None = None
        self._stopped_for_fault = False
        self._active = False
        self._heartbeat = time.monotonic()
        self._step_started = 0.0
        self._stop_lock = threading.Lock()
        try:
            ChannelFactoryInitialize(rc.dds_domain, rc.network_interface)
            self.sport = SportClient()
            self.sport.SetTimeout(rc.sdk_timeout_s)
            self.sport.Init()
            self.stopper = SportClient()  # the stop path's own short reply timeout
            self.stopper.SetTimeout(rc.stop_timeout_s)
            self.stopper.Init()
            self.odom = Odometry()
            self.sub = ChannelSubscriber(ODOMETRY_TOPIC, SportModeState_)
            self.sub.Init(self.odom.handler, 10)
        except MissingDependencyError:
            raise
        except Exception as exc:
            raise RobotError(f"cannot connect to the Go2 over DDS: {exc}", where=f"interface {rc.network_interface}",
                             fix="check the cable / robot.network_interface and robot.dds_domain "
                                 "(only the Go2 EDU exposes DDS)") from exc
        deadline = time.monotonic() + first_odometry_timeout_s
        while self.odom.latest()[4] == math.inf and time.monotonic() < deadline:
            time.sleep(0.01)
        if self.odom.latest()[4] == math.inf:
            raise RobotError(f"no odometry on {ODOMETRY_TOPIC} within {first_odometry_timeout_s:g} s",
                             fix="is the robot in sport mode and on the same network interface?")
        x, y, _, yaw, _ = self.odom.latest()
        self.ref = (x, y, yaw)
        self._closing = threading.Event()
        self._watchdog = threading.Thread(target=self._watch, name="go2-watchdog", daemon=True)
        self._watchdog.start()

    # ------------------------------------------------------------------ safety
    def _stop_call(self, name: str) -> None:
        """``StopMove`` / ``Damp`` on the stop client (waits at most ``robot.stop_timeout_s``); never raises."""
        try:
            code = getattr(self.stopper, name)()
        except Exception as exc:  # noqa: BLE001 - nothing more we can do than to log
            log.error("%s failed: %s", name, exc)
            return
        if code not in (0, None):
            hint = " (no reply within robot.stop_timeout_s)" if code == RPC_ERR_CLIENT_API_TIMEOUT else ""
            log.error("%s returned code %s%s", name, code, hint)

    def stop_move(self) -> None:
        self._stop_call("StopMove")

    def fault_stop(self, reason: str) -> None:
        """StopMove + Damp, once per fault; safe from any thread."""
        with self._stop_lock:
            if self._fault is None:
                self._fault = reason
            if self._stopped_for_fault:
                return
            self._stopped_for_fault = True
        log.error("Go2 fault: %s -> StopMove + Damp", reason)
        self._stop_call("StopMove")
        self._stop_call("Damp")

    def _watch(self) -> None:
        stall = max(0.25, 3 * self.period)
        while not self._closing.wait(0.02):
            if not self._active or self._fault is not None:
                continue
            now = time.monotonic()
            age = self.odom.latest()[4]
            if age > self.rc.odom_stale_s:
                self.fault_stop(f"stale odometry: no {ODOMETRY_TOPIC} for {age:.2f} s")
            elif now - self._heartbeat > stall:
                self.fault_stop(f"control loop stalled for {now - self._heartbeat:.2f} s")
            elif now - self._step_started > self.rc.step_timeout_s + stall:
                self.fault_stop("step time exceeded")

    def _raise_fault(self) -> None:
        raise RobotError(f"Go2 stopped: {self._fault}", fix="clear the obstacle / check odometry and network, "
                         "stand the robot up and restart the trial")

    # ------------------------------------------------------------------ motion
    def pose(self) -> tuple[list[float], float]:
        x, y, z, yaw, _ = self.odom.latest()
        return [x, y, z], yaw

    def targets(self, action: str) -> tuple[float, float, float]:
        x, y, yaw = self.ref
        if action == "forward":
            return x + FORWARD_STEP_M * math.cos(yaw), y + FORWARD_STEP_M * math.sin(yaw), yaw
        if action in ("left", "right"):
            sign = 1.0 if action == "left" else -1.0
            return x, y, wrap(yaw + sign * math.radians(TURN_ANGLE_DEG))
        raise RobotError(f"the Go2 cannot execute {action!r}", fix="send forward, left or right")

    def execute(self, action: str) -> None:
        if self._fault is not None:
            self._raise_fault()
        tx, ty, tyaw = self.targets(action)
        rc = self.rc
        self._step_started = self._heartbeat = time.monotonic()
        self._active = True
        prev: tuple[float, float] | None = None
        t_prev = self._step_started
        bad_codes = 0
        try:
            while True:
                now = time.monotonic()
                self._heartbeat = now
                if self._fault is not None:
                    self._raise_fault()
                x, y, _, yaw, age = self.odom.latest()
                if age > rc.odom_stale_s:
                    self.fault_stop(f"stale odometry: no {ODOMETRY_TOPIC} for {age:.2f} s")
                    self._raise_fault()
                if now - self._step_started > rc.step_timeout_s:
                    self.fault_stop(f"step time exceeded ({rc.step_timeout_s:g} s for '{action}')")
                    self._raise_fault()
                along = (tx - x) * math.cos(yaw) + (ty - y) * math.sin(yaw)
                eyaw = wrap(tyaw - yaw)
                if (action == "forward" and abs(along) < rc.position_tolerance_m) or (
                        action != "forward" and abs(eyaw) < rc.yaw_tolerance_rad):
                    break
                dt = max(1e-3, now - t_prev)
                d_along, d_yaw = (0.0, 0.0) if prev is None else ((along - prev[0]) / dt, (eyaw - prev[1]) / dt)
                prev, t_prev = (along, eyaw), now
                vx = clamp(rc.kp * along + rc.kd * d_along, rc.max_vx) if action == "forward" else 0.0
                vyaw = clamp(rc.kp * eyaw + rc.kd * d_yaw, rc.max_vyaw)
                code = self.sport.Move(vx, 0.0, vyaw)
                bad_codes = bad_codes + 1 if code not in (0, None) else 0
                if bad_codes >= 5:
                    self.fault_stop(f"Move keeps failing (code {code})")
                    self._raise_fault()
                time.sleep(max(0.0, self.period - (time.monotonic() - now)))
        except RobotError:
            raise
        except KeyboardInterrupt:
            self.stop_move()
            raise
        except Exception as exc:
            self.fault_stop(f"{type(exc).__name__} during '{action}': {exc}")
            self._raise_fault()
        finally:
            self._active = False
        self.ref = (tx, ty, tyaw)

    def close(self) -> None:
        self._closing.set()
        self.stop_move()
        try:
            self.sub.Close()
        except Exception:  # pragma: no cover
            pass


class Go2Robot:
    """The trial loop's robot: Go2 motion + the panoramic camera."""

    name = "go2"
    simulated = False

    def __init__(self, cfg: Any, camera: Any = None, driver: Go2Driver | None = None):
        from .camera import PanoramaCamera

        if driver is None:
            load_sdk()  # a missing SDK is reported before the camera is opened
        self.camera = camera or PanoramaCamera.from_config(cfg.robot)
        try:
            self.driver = driver or Go2Driver(cfg.robot)
        except BaseException:
            self.camera.close()
            raise

    def capture(self) -> Any:
        return self.camera.read()

    def pose(self) -> tuple[list[float], float]:
        return self.driver.pose()

    def execute(self, action: str) -> None:
        self.driver.execute(action)

    def halt(self) -> None:
        self.driver.stop_move()

    def emergency_stop(self, fault: bool = True) -> None:
        if fault:
            self.driver.fault_stop(self.driver._fault or "trial aborted")
        else:
            self.driver.stop_move()

    def close(self) -> None:
        try:
            self.driver.close()
        finally:
            self.camera.close()

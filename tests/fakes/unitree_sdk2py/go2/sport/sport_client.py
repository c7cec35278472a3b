"""Fake of ``unitree_sdk2py.go2.sport.sport_client`` (SportClient API subset used by panovln).

As in the real client (``rpc/client.py``): ``Move`` is sent without waiting for a reply
(``_CallNoReply``); ``StopMove``, ``Damp``, ``StandUp`` and ``BalanceStand`` are ``_Call``s that send
the request and then wait up to the ``SetTimeout`` value for the service's reply. When the sport
service does not answer (``world().service_unresponsive``) they block that long and return
``RPC_ERR_CLIENT_API_TIMEOUT`` (3104), and the robot has not acknowledged the command.
"""

from __future__ import annotations

import time

from ... import _fake_world

SPORT_SERVICE_NAME = "sport"
RPC_OK = 0
RPC_ERR_CLIENT_API_NOT_REG = 3103
RPC_ERR_CLIENT_API_TIMEOUT = 3104


class SportClient:
    def __init__(self, enableLease: bool = False):
        self._timeout = 1.0
        self._inited = False

    def SetTimeout(self, timeout: float) -> None:
        self._timeout = float(timeout)
        _fake_world.world().record("SetTimeout", timeout)

    def Init(self) -> None:
        w = _fake_world.world()
        if w.initialized is None:
            raise Exception("channel factory is not initialized")
        self._inited = True
        w.record("Init")

    def Move(self, vx: float, vy: float, vyaw: float) -> int:
        w = _fake_world.world()
        w.record("Move", vx, vy, vyaw)
        if w.move_hang_s:
            time.sleep(w.move_hang_s)
        if w.move_error is not None:
            raise w.move_error
        if not self._inited:
            return RPC_ERR_CLIENT_API_NOT_REG  # Init() was never called
        w.move(vx, vy, vyaw)
        return 0

    def _call(self, name: str, apply=None) -> int:
        """A request that waits for the reply: sent at once, answered or timed out after ``_timeout``."""
        w = _fake_world.world()
        w.record(name)  # the request is on the wire from here
        if w.service_unresponsive:
            time.sleep(self._timeout)
            return RPC_ERR_CLIENT_API_TIMEOUT
        if not self._inited:
            return RPC_ERR_CLIENT_API_NOT_REG
        if apply is not None:
            apply()
        return w.reply_code

    def StopMove(self) -> int:
        return self._call("StopMove", _fake_world.world().stop_move)

    def Damp(self) -> int:
        return self._call("Damp", _fake_world.world().damp)

    def StandUp(self) -> int:
        return self._call("StandUp")

    def BalanceStand(self) -> int:
        return self._call("BalanceStand")

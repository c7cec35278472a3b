"""HTTP client of the policy server (DESIGN §4.6): one ``/v1/plan`` call -> a validated plan."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import ServerError, ServerUnreachableError
from .protocol import HEALTH_PATH, PLAN_PATH, RESET_PATH, check_plan_response


@dataclass(frozen=True)
class PlanReply:
    actions: list[str]
    uncertainty: list[float]
    execute: int
    latency_s: float  # server-side inference time
    model: str
    session: str
    round_trip_s: float  # request sent -> response parsed (inference + network + coding)
    warnings: tuple[str, ...] = ()  # the server's caveats (e.g. a call without 'frames')


class PlanClient:
    def __init__(self, url: str, *, timeout_s: float = 10.0, token: str | None = None,
                 delay_s: float = 0.0, transport: Any = None):
        import httpx

        self.url = url.rstrip("/")
        self.delay_s = float(delay_s)  # injected network delay (simulated robot): half each way
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self._http = httpx.Client(base_url=self.url, timeout=httpx.Timeout(timeout_s), headers=headers,
                                  transport=transport, trust_env=False)
        self._httpx = httpx

    def _fail(self, what: str, cls: type[ServerError] = ServerError, *, status: int | None = None,
              code: str | None = None) -> ServerError:
        return cls(what, where=self.url, status=status, code=code,
                   fix="check that 'panovln serve-robot --server' runs there and is reachable "
                       "(robot.server_url, robot.request_timeout_s)")

    def _unreachable(self, exc: Exception) -> ServerError:
        return self._fail(f"policy server unreachable: {type(exc).__name__}: {exc}", ServerUnreachableError)

    def _refused(self, r: Any) -> ServerError:
        """An error answer as a :class:`ServerError` carrying its status and JSON ``error`` code."""
        code = None
        try:
            body = r.json()
            code = body.get("error")
            msg = f"{code}: {body.get('detail')}"
        except Exception:
            msg = r.text[:300]
        return self._fail(f"policy server refused the request ({r.status_code}) — {msg}", status=r.status_code,
                          code=code if isinstance(code, str) else None)

    def health(self) -> dict:
        try:
            r = self._http.get(HEALTH_PATH)
        except self._httpx.HTTPError as exc:
            raise self._unreachable(exc) from exc
        if r.status_code != 200:
            raise self._fail(f"health check answered {r.status_code}: {r.text[:200]}", status=r.status_code)
        return r.json()

    def plan(self, jpeg: bytes, *, instruction: str, session: str, reset: bool, step: int,
             frames: Sequence[bytes] = ()) -> PlanReply:
        """One ``/v1/plan`` call. ``frames``: JPEGs of the observations after each action executed since
        the previous call except the last (``jpeg``), oldest first: E - 1 after E actions (DESIGN §4.6)."""
        t0 = time.perf_counter()
        if self.delay_s:
            time.sleep(self.delay_s / 2)
        data = {"instruction": instruction, "session": session, "reset": "true" if reset else "false",
                "step": str(int(step))}
        files = [("image", ("frame.jpg", jpeg, "image/jpeg"))]
        files += [("frames", (f"frame{k:03d}.jpg", f, "image/jpeg")) for k, f in enumerate(frames)]
        try:
            r = self._http.post(PLAN_PATH, data=data, files=files)
        except self._httpx.TimeoutException as exc:
            raise self._fail(f"policy server too slow: no answer within the request timeout ({exc})") from exc
        except self._httpx.HTTPError as exc:
            raise self._unreachable(exc) from exc
        if r.status_code != 200:
            raise self._refused(r)
        try:
            resp = check_plan_response(r.json())
        except Exception as exc:
            raise self._fail(f"policy server sent an invalid plan: {exc}") from exc
        if self.delay_s:
            time.sleep(self.delay_s / 2)
        return PlanReply(list(resp.actions), list(resp.uncertainty), resp.execute, resp.latency_s, resp.model,
                         resp.session, time.perf_counter() - t0, tuple(resp.warnings or ()))

    def reset(self, session: str) -> None:
        try:
            self._http.post(RESET_PATH, data={"session": session})
        except self._httpx.HTTPError:
            pass  # best effort: the server drops idle sessions anyway

    def close(self) -> None:
        self._http.close()

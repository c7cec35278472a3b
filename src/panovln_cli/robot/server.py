"""The policy server (FastAPI + uvicorn): ``create_app(policy, cfg)`` and ``serve(...)``.

It loads the policy once, keeps a per-session history of the latest frames (one per executed action:
the call's ``frames`` and ``image``), runs one model call
at a time and batches the requests of concurrent sessions into it (``robot.max_batch``,
``robot.batch_wait_ms``; see ``service.py``), applies the execution strategy (CGE by default) and
answers malformed input with a 4xx JSON ``{"error", "detail"}`` while it keeps serving. Binds 127.0.0.1 unless told otherwise;
an optional bearer token (``robot.token_env``) guards ``/v1/plan`` and ``/v1/reset``.
"""


import hmac
import json
import logging
import os
from dataclasses import dataclass
from typing import Any

from ..errors import ConfigError, ServerError
from .openapi import openapi_schema
from .protocol import (
    HEALTH_PATH,
    PLAN_PATH,
    RESET_PATH,
    HealthResponse,
    PlanRequest,
    ProtocolError,
    ResetRequest,
    ResetResponse,
    check_jpeg,
    decode_jpeg,
    jpeg_scale,
    parse_bool,
)
from .service import PlanService

log = logging.getLogger(__name__)
FORM_FIELDS = ("instruction", "session", "reset", "step")


class BodyLimitMiddleware:
    """Pure ASGI: refuse bodies over ``limit`` bytes (declared or streamed) with a 413 JSON error."""

    def __init__(self, app: Any, limit: int):
        self.app = app
        self.limit = int(limit)

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        for name, value in scope.get("headers", []):
            if name == b"content-length":
                try:
                    declared = int(value)
                except ValueError:
                    await _send_json(send, 400, "invalid request", "malformed Content-Length header")
                    return
                if declared > self.limit:
                    await _send_json(send, 413, "request too large",
                                     f"{declared} bytes > limit {self.limit} (robot.max_request_mb)")
                    return
        seen = 0
        too_large = False

        async def limited_receive() -> dict:
            nonlocal seen, too_large
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.limit:
                    too_large = True
                    raise _BodyTooLarge(self.limit)
            return message

        started = False

        async def tracking_send(message: dict) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, limited_receive, tracking_send)
        except _BodyTooLarge as exc:
            if not started:
                await _send_json(send, 413, exc.error, exc.detail)


class _BodyTooLarge(ProtocolError):
    """Raised by the body reader when a streamed (e.g. chunked) body passes the limit: a 413 wherever
    it surfaces (the app's ProtocolError handler or, past it, the middleware)."""

    def __init__(self, limit: int):
        super().__init__("request too large", f"body exceeds {limit} bytes (robot.max_request_mb)", 413)


async def _send_json(send: Any, status: int, error: str, detail: str) -> None:
    body = json.dumps({"error": error, "detail": detail}).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]})
    await send({"type": "http.response.body", "body": body})


def _token_from_cfg(cfg: Any) -> str | None:
    env = cfg.robot.token_env
    if not env:
        return None
    token = os.environ.get(env)
    if not token:
        raise ConfigError(f"robot.token_env names ${env}, which is not set or empty", where="robot.token_env",
                          fix=f"export {env}=<secret> (the client sends it as 'Authorization: Bearer ...')")
    return token


def _err(status: int, error: str, detail: str) -> Any:
    from fastapi.responses import JSONResponse

    return JSONResponse({"error": error, "detail": detail}, status_code=status)


def _install_error_handlers(app: Any) -> None:
    """Every failure answers the DESIGN §4.6 JSON ``{"error", "detail"}``; the server keeps serving."""
    from fastapi import Request
    from fastapi.exceptions import RequestValidationError
    from starlette.exceptions import HTTPException as StarletteHTTPException

    @app.exception_handler(ProtocolError)
    async def _protocol(_: Request, exc: ProtocolError) -> Any:
        return _err(exc.status, exc.error, exc.detail)

    @app.exception_handler(RequestValidationError)
    async def _validation(_: Request, exc: RequestValidationError) -> Any:
        return _err(422, "invalid request", _describe(exc.errors()))

    @app.exception_handler(StarletteHTTPException)
    async def _http(_: Request, exc: StarletteHTTPException) -> Any:
        names = {404: "not found", 405: "method not allowed"}
        resp = _err(exc.status_code, names.get(exc.status_code, "http error"), str(exc.detail))
        for name, value in (exc.headers or {}).items():  # e.g. the 405's Allow
            resp.headers[name] = value
        return resp

    @app.exception_handler(Exception)
    async def _internal(_: Request, exc: Exception) -> Any:  # the server keeps serving
        log.exception("request failed")
        return _err(500, "internal error", f"{type(exc).__name__}: {exc}")


@dataclass(frozen=True)
class _Limits:
    token: str | None
    body: int  # bytes, 0 = no limit
    max_pixels: int
    max_frames: int


def _check_auth(request: Any, token: str | None) -> None:
    if token is None:
        return
    got = request.headers.get("authorization", "")
    scheme, _, value = got.partition(" ")
    if scheme.lower() != "bearer" or not hmac.compare_digest(value.strip().encode(), token.encode()):
        raise ProtocolError("unauthorized", "missing or wrong bearer token (header 'Authorization: "
                            "Bearer <token>')", 401)


def _too_many_frames(n: int | None, max_frames: int) -> ProtocolError:
    got = f"{n}" if n is not None else f"more than {max_frames}"
    return ProtocolError("too many frames", f"the call sent {got} 'frames' parts, more than "
                         f"robot.max_frames_per_call = {max_frames}; call the server more often (fewer "
                         "actions executed between calls) or raise the limit", 422)  # a maxItems violation


async def _read_form(request: Any, lim: _Limits) -> Any:
    ctype = request.headers.get("content-type", "")
    if not ctype.startswith(("multipart/form-data", "application/x-www-form-urlencoded")):
        raise ProtocolError("invalid request", "send a multipart/form-data body with the fields "
                            "image, instruction, session, reset, step (and optional frames)", 415)
    try:  # image + the frames allowed + one more, so that one too many is told apart from a flood
        return await request.form(max_files=lim.max_frames + 2, max_fields=16,
                                  max_part_size=lim.body or 1024 * 1024)
    except ProtocolError:  # the body limit (413) on a streamed body
        raise
    except Exception as exc:  # malformed multipart
        if "too many files" in str(exc).lower():
            raise _too_many_frames(None, lim.max_frames) from exc
        raise ProtocolError("invalid request", f"cannot parse the form: {exc}", 400) from exc


def _is_file(part: Any) -> bool:
    return not isinstance(part, str) and hasattr(part, "read")


def _plan_form(form: Any, lim: _Limits) -> tuple[PlanRequest, Any, list[Any]]:
    """The ``/v1/plan`` form checked field by field: (request, image part, frames parts)."""
    from pydantic import ValidationError

    missing = [f for f in ("image", *FORM_FIELDS) if f not in form and f != "reset"]
    if missing:
        raise ProtocolError("missing fields", f"the form lacks: {', '.join(missing)}", 422)
    images = form.getlist("image")
    if len(images) != 1:
        raise ProtocolError("invalid image", f"send exactly one 'image' part (got {len(images)}); the "
                            "observations before it go in 'frames'", 422)
    if not _is_file(images[0]):
        raise ProtocolError("invalid image", "'image' must be a file part (JPEG)", 422)
    frame_parts = form.getlist("frames")
    if len(frame_parts) > lim.max_frames:
        raise _too_many_frames(len(frame_parts), lim.max_frames)
    if not all(_is_file(f) for f in frame_parts):
        raise ProtocolError("invalid frames", "'frames' must be file parts (JPEG), one per observation", 422)
    values = {f: form.get(f) for f in FORM_FIELDS}
    if any(v is not None and not isinstance(v, str) for v in values.values()):
        raise ProtocolError("invalid request", "instruction, session, reset and step are text fields", 422)
    try:
        step = int(str(values["step"]).strip())
    except ValueError:
        raise ProtocolError("bad step", f"'step' must be an integer, got {values['step']!r}", 422) from None
    try:
        req = PlanRequest(instruction=values["instruction"], session=values["session"],
                          reset=parse_bool(values["reset"] or "false"), step=step)
    except ValidationError as exc:
        raise ProtocolError("invalid request", _describe(exc.errors()), 422) from None
    return req, images[0], frame_parts


async def _plan(request: Any, svc: PlanService, lim: _Limits) -> Any:
    from starlette.concurrency import run_in_threadpool

    _check_auth(request, lim.token)
    req, image_part, frame_parts = _plan_form(await _read_form(request, lim), lim)
    data = await image_part.read()
    frame_data = [await f.read() for f in frame_parts]
    names = [f"'frames' part {k} (0-based, oldest first)" for k in range(len(frame_data))]
    size = check_jpeg(data, lim.max_pixels)  # every header (image, then frames) before any pixel is decoded
    frame_sizes = [check_jpeg(blob, lim.max_pixels, name) for blob, name in zip(frame_data, names)]

    def decode_and_plan() -> Any:  # one thread hop
        from ..erp import resize

        # each frame is shrunk to the history size as soon as it is decoded: one full-size frame
        # in memory at a time, whatever the count (service.plan's own resize is then a no-op); with
        # robot.decode_reduced each JPEG is decoded at the smallest scale that covers what the policy needs
        hist = svc.history_size if svc.decode_need is not None else None
        frames = [resize(decode_jpeg(blob, lim.max_pixels, name, jpeg_scale(*fs, hist)), *svc.history_size)
                  for blob, name, fs in zip(frame_data, names, frame_sizes)]
        return svc.plan(req, decode_jpeg(data, lim.max_pixels, scale=jpeg_scale(*size, svc.decode_need)), frames)

    resp = await run_in_threadpool(decode_and_plan)
    return resp.model_dump(exclude_none=True)


async def _reset_session(request: Any, lim: _Limits) -> str:
    """The session named by a ``/v1/reset`` body (JSON or form), checked like ``/v1/plan``'s."""
    from pydantic import ValidationError

    _check_auth(request, lim.token)
    ctype = request.headers.get("content-type", "")
    session = None
    if ctype.startswith("application/json"):
        try:
            body = await request.json()
        except ProtocolError:
            raise
        except Exception:  # noqa: BLE001 - any decode failure is the client's 400
            raise ProtocolError("invalid request", "the body is not valid JSON", 400) from None
        session = body.get("session") if isinstance(body, dict) else None
    else:
        form = await _read_form(request, lim)
        session = form.get("session")
    if session is None:
        raise ProtocolError("missing fields", "the request lacks 'session'", 422)
    if not isinstance(session, str):
        raise ProtocolError("invalid request", "'session' must be a text field", 422)
    try:
        return ResetRequest(session=session).session  # the same rule as /v1/plan
    except ValidationError as exc:
        raise ProtocolError("invalid request", _describe(exc.errors()), 422) from None


def create_app(policy: Any, cfg: Any, *, model_id: str | None = None, token: str | None = None,
               service: PlanService | None = None) -> Any:
    """Build the FastAPI app around one loaded policy. ``token`` defaults to ``$robot.token_env``."""
    from fastapi import FastAPI, Request

    svc = service or PlanService(policy, cfg, model_id=model_id)
    token = token if token is not None else _token_from_cfg(cfg)
    lim = _Limits(token=token, body=int(cfg.robot.max_request_mb * 1024 * 1024),
                  max_pixels=int(cfg.robot.max_pixels), max_frames=int(cfg.robot.max_frames_per_call))
    app = FastAPI(title="panovln policy server", version="1", docs_url=None, redoc_url=None,
                  openapi_url="/openapi.json")
    app.state.service = svc
    schema = openapi_schema(cfg, auth=token is not None)
    app.openapi = lambda: schema  # the hand-written contract (the routes read the form themselves)
    _install_error_handlers(app)

    @app.get(HEALTH_PATH)
    async def health() -> dict:
        return HealthResponse(model=svc.model_id).model_dump()

    @app.post(PLAN_PATH)
    async def plan(request: Request) -> Any:
        return await _plan(request, svc, lim)

    @app.post(RESET_PATH)
    async def reset(request: Request) -> Any:
        session = await _reset_session(request, lim)
        existed = svc.reset(session)
        return ResetResponse(session=session, existed=existed).model_dump()

    return BodyLimitMiddleware(app, lim.body) if lim.body else app


def _describe(errors: list[dict]) -> str:
    parts = []
    for e in errors[:5]:
        loc = ".".join(str(x) for x in e.get("loc", ()) if x not in ("body",))
        parts.append(f"{loc or 'request'}: {e.get('msg', 'invalid')}")
    return "; ".join(parts) or "invalid request"


def serve(app: Any, host: str = "127.0.0.1", port: int = 8765, *, log_level: str = "warning",
          on_ready: Any = None) -> None:
    """Run uvicorn in this process until Ctrl-C; ``on_ready(host, port)`` once listening."""
    import socket

    import uvicorn

    try:
        # proto=IPPROTO_TCP matters: asyncio sets TCP_NODELAY on accepted sockets only for TCP-proto
        # listeners; without it Nagle + delayed ACK add ~40 ms to every keep-alive response
        sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM,
                             socket.IPPROTO_TCP)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
    except OSError as exc:
        raise ServerError(f"cannot listen on {host}:{port}: {exc.strerror or exc}", where=f"{host}:{port}",
                          fix="choose another --port (or stop the process that holds it)") from exc
    sock.listen(128)
    actual = sock.getsockname()[1]
    config = uvicorn.Config(app, log_level=log_level, access_log=False, timeout_keep_alive=30)
    server = uvicorn.Server(config)
    if on_ready is not None:
        on_ready(host, actual)
    server.run(sockets=[sock])

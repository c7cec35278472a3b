"""The robot server's published contract: ``GET /openapi.json`` (DESIGN §4.6).

Written by hand because the routes read their multipart form themselves (so FastAPI cannot infer
it); the limits come from the config the server runs with. ``tests/robot/test_openapi.py`` keeps it
true: every response of the live server must match it (schemathesis, slow) and the documented
limits must be the enforced ones.
"""

from __future__ import annotations

from typing import Any

from .protocol import (
    ASPECT_TOLERANCE_PX,
    HEALTH_PATH,
    MAX_INSTRUCTION_CHARS,
    MAX_SESSION_CHARS,
    MAX_STEP,
    PLAN_PATH,
    RESET_PATH,
)

ACTION_WORDS = ["stop", "forward", "left", "right"]
ERROR_CODES = {
    400: "corrupt or truncated JPEG, malformed form or JSON body",
    401: "missing or wrong bearer token",
    404: "unknown session (open it with reset=true)",
    409: "step went backwards, or the instruction changed within a session",
    413: "body larger than robot.max_request_mb, or image or frame larger than robot.max_pixels",
    415: "not a JPEG, or the body is not a form",
    422: "missing or invalid field, a panorama that is not 2:1, more frames than robot.max_frames_per_call, "
         "or a 'frames' count that disagrees with the change in step",
    500: "the policy raised (the server keeps serving)",
}
SESSION_SCHEMA = {"type": "string", "minLength": 1, "maxLength": MAX_SESSION_CHARS,
                  "pattern": f"^[A-Za-z0-9_.:-]{{1,{MAX_SESSION_CHARS}}}$"}


def _error_response(text: str) -> dict:
    return {"description": text, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Error"}}}}


def _errors(*codes: int) -> dict:
    return {str(c): _error_response(ERROR_CODES[c]) for c in codes}


def openapi_schema(cfg: Any, *, auth: bool = False) -> dict:
    """The OpenAPI 3.0 document of the server built from ``cfg`` (``auth``: a bearer token is required)."""
    rc = cfg.robot
    limit_mb = float(rc.max_request_mb)
    plan_form = {
        "type": "object",
        "required": ["image", "instruction", "session", "step"],
        "properties": {
            "image": {"type": "string", "format": "binary",
                      "description": f"image/jpeg, an equirectangular panorama with W = 2H (+-{ASPECT_TOLERANCE_PX} px;"
                                     f" odd sizes are resized to 2:1), at most {int(rc.max_pixels)} pixels "
                                     "(robot.max_pixels)"},
            "instruction": {"type": "string", "minLength": 1, "maxLength": MAX_INSTRUCTION_CHARS,
                            "pattern": "\\S", "description": "the navigation instruction (not blank)"},
            "session": SESSION_SCHEMA,
            "reset": {"type": "string", "enum": ["true", "false"], "default": "false",
                      "description": "true opens or restarts the session and clears its history"},
            "step": {"type": "integer", "minimum": 0, "maximum": MAX_STEP,
                     "description": "actions executed so far in this session; never decreases"},
            "frames": {"type": "array", "maxItems": int(rc.max_frames_per_call),
                       "items": {"type": "string", "format": "binary"},
                       "description": "repeated image/jpeg parts, oldest first: the observations after each "
                                      "action executed since the previous call except the last, which is "
                                      "'image' (same checks as 'image'). A continuing session sends "
                                      "step - previous step - 1 of them (E - 1), a reset call step of them "
                                      "(the observations at steps 0..step-1); another count is a 422. "
                                      "Without them the call is served and the answer carries 'warnings'. "
                                      f"At most {int(rc.max_frames_per_call)} (robot.max_frames_per_call; more: 422)"},
        },
    }
    plan_ok = {
        "type": "object", "additionalProperties": False,
        "required": ["actions", "uncertainty", "execute", "latency_s", "model", "session"],
        "properties": {
            "actions": {"type": "array", "items": {"type": "string", "enum": ACTION_WORDS}},
            "uncertainty": {"type": "array", "items": {"type": "number", "minimum": 0},
                            "description": "u_i = -log q_i(a_i), capped at 1e6"},
            "execute": {"type": "integer", "minimum": 0, "description": "E: how many actions to execute"},
            "latency_s": {"type": "number", "minimum": 0},
            "model": {"type": "string"},
            "session": {"type": "string"},
            "warnings": {"type": "array", "items": {"type": "string"},
                         "description": "present when the call was served with a caveat, e.g. sent no 'frames' "
                                        "after several executed actions (history spaced one frame per call)"},
        },
    }
    reset_body = {"type": "object", "required": ["session"], "properties": {"session": SESSION_SCHEMA}}
    security = [{"bearer": []}] if auth else []
    doc: dict[str, Any] = {
        "openapi": "3.0.3",
        "info": {"title": "panovln policy server", "version": "1",
                 "description": f"Limits: request body {limit_mb:g} MiB (robot.max_request_mb), "
                                f"{int(rc.max_pixels)} decoded pixels per image (robot.max_pixels), "
                                f"{int(rc.max_frames_per_call)} frames per call (robot.max_frames_per_call), "
                                f"{int(rc.max_sessions)} sessions (robot.max_sessions, least recently used "
                                f"dropped), {int(rc.session_history)} history frames per session stored at "
                                f"{tuple(cfg.policy.history_erp_size)} (robot.session_history), step <= {MAX_STEP}."},
        "paths": {
            PLAN_PATH: {"post": {
                "operationId": "plan", "summary": "plan the next actions from the current panorama",
                "security": security,
                "requestBody": {"required": True, "content": {"multipart/form-data": {"schema": plan_form}}},
                "responses": {"200": {"description": "the plan", "content": {"application/json": {
                    "schema": plan_ok}}}, **_errors(400, 401, 404, 409, 413, 415, 422, 500)},
            }},
            RESET_PATH: {"post": {
                "operationId": "reset", "summary": "forget a session", "security": security,
                "requestBody": {"required": True, "content": {
                    "multipart/form-data": {"schema": reset_body},
                    "application/x-www-form-urlencoded": {"schema": reset_body},
                    "application/json": {"schema": reset_body}}},
                "responses": {"200": {"description": "whether the session existed", "content": {
                    "application/json": {"schema": {
                        "type": "object", "additionalProperties": False, "required": ["session", "existed"],
                        "properties": {"session": {"type": "string"}, "existed": {"type": "boolean"}}}}}},
                    **_errors(400, 401, 413, 415, 422, 500)},
            }},
            HEALTH_PATH: {"get": {
                "operationId": "health", "summary": "liveness and the loaded model",
                "responses": {"200": {"description": "serving", "content": {"application/json": {"schema": {
                    "type": "object", "additionalProperties": False, "required": ["status", "model"],
                    "properties": {"status": {"type": "string", "enum": ["ok"]}, "model": {"type": "string"}}}}}}},
            }},
        },
        "components": {"schemas": {"Error": {
            "type": "object", "additionalProperties": False, "required": ["error", "detail"],
            "properties": {"error": {"type": "string"}, "detail": {"type": "string"}}}}},
    }
    if auth:
        doc["components"]["securitySchemes"] = {"bearer": {"type": "http", "scheme": "bearer"}}
    return doc

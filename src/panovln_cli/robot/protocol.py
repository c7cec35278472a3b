"""The robot server's wire protocol (DESIGN §4.6): typed models, JPEG coding and validation.

``POST /v1/plan`` (multipart form): ``image`` (JPEG file, a 2:1 panorama), ``instruction``,
``session``, ``reset`` (``true``/``false``), ``step`` (actions executed so far) and optional
repeated ``frames`` (JPEG files, oldest first: the observations after each action executed since
the previous call except the last, which is ``image``; see :func:`expected_frames`). Responses are
JSON only; images travel as JPEG bytes. Nothing is ever unpickled.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

API_VERSION = "v1"
PLAN_PATH = f"/{API_VERSION}/plan"
HEALTH_PATH = f"/{API_VERSION}/health"
RESET_PATH = f"/{API_VERSION}/reset"
JPEG_MAGIC = b"\xff\xd8\xff"
MAX_SESSION_CHARS = 128
SESSION_PATTERN = r"^[A-Za-z0-9_.:\-]+$"  # one rule for /v1/plan and /v1/reset
MAX_INSTRUCTION_CHARS = 4096
MAX_STEP = 1_000_000  # 'step' is an int in [0, MAX_STEP] (README, openapi.json)
ASPECT_TOLERANCE_PX = 1  # |W - 2H| allowed (odd encoder sizes); such frames are resized to exactly 2:1


class ProtocolError(ValueError):
    """A malformed request: ``status`` (4xx), a short ``error`` and a ``detail`` for the user."""

    def __init__(self, error: str, detail: str, status: int = 400):
        super().__init__(f"{error}: {detail}")
        self.error = error
        self.detail = detail
        self.status = status


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PlanRequest(_Model):
    """The form fields of ``POST /v1/plan`` (the image travels beside them)."""

    instruction: str = Field(min_length=1, max_length=MAX_INSTRUCTION_CHARS)
    session: str = Field(min_length=1, max_length=MAX_SESSION_CHARS, pattern=SESSION_PATTERN)
    reset: bool = False
    step: int = Field(ge=0, le=MAX_STEP)

    @field_validator("instruction")
    @classmethod
    def _not_blank(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("instruction is blank")
        return v


class ResetRequest(_Model):
    """``POST /v1/reset``: the same session rule as ``/v1/plan``."""

    session: str = Field(min_length=1, max_length=MAX_SESSION_CHARS, pattern=SESSION_PATTERN)


class PlanResponse(_Model):
    actions: list[Literal["stop", "forward", "left", "right"]]
    uncertainty: list[float]
    execute: int = Field(ge=0)
    latency_s: float = Field(ge=0)
    model: str
    session: str
    warnings: list[str] | None = None  # e.g. a call without 'frames' (history spaced one frame per call)


def expected_frames(step: int, previous_step: int | None) -> int:
    """How many ``frames`` a ``/v1/plan`` call at ``step`` carries (DESIGN §4.6).

    The server's history holds, like training and simulation, the start observation and one frame
    per executed action: after a call at ``step`` it is ``step + 1`` frames long and ``image`` is
    frame ``step``. A continuing session (``previous_step``: the step of its last successful call,
    whose ``image`` the history already holds) needs the observations after the actions
    ``previous_step + 1 .. step - 1``: ``step - previous_step - 1`` frames (E - 1 after E executed
    actions; 0 when the step did not change, and then ``image`` replaces the newest frame). A
    first or reset call (``previous_step`` None: nothing held, the step change counts from 0)
    needs the observations at steps ``0 .. step - 1``: ``step`` frames (0 for a trial opened at
    step 0, which is what clients do)."""
    if previous_step is None:
        return int(step)
    return max(int(step) - int(previous_step) - 1, 0)


class HealthResponse(_Model):
    status: Literal["ok"] = "ok"
    model: str


class ResetResponse(_Model):
    session: str
    existed: bool


class ErrorResponse(_Model):
    error: str
    detail: str


def parse_bool(text: str | bool, field: str = "reset") -> bool:
    if isinstance(text, bool):
        return text
    t = str(text).strip().lower()
    if t in ("true", "1", "yes"):
        return True
    if t in ("false", "0", "no", ""):
        return False
    raise ProtocolError("invalid field", f"'{field}' must be true or false, got {text!r}", 422)


def is_erp_shape(width: int, height: int) -> bool:
    return height > 0 and abs(width - 2 * height) <= ASPECT_TOLERANCE_PX


# SOFn markers carry the frame size; C4 (DHT), C8 (JPG extension) and CC (DAC) share the range
_SOF_MARKERS = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}


def jpeg_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from the JPEG's frame header (SOFn), without decoding; None if there is none."""
    i, n = 2, len(data)
    while i + 4 <= n:
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        if marker in (0x01, *range(0xD0, 0xD8)):  # standalone markers
            i += 2
            continue
        if marker in (0xD9, 0xDA):  # end of image / start of scan before any frame header
            return None
        length = int.from_bytes(data[i + 2:i + 4], "big")
        if length < 2:
            return None
        if marker in _SOF_MARKERS:
            if i + 9 > n:
                return None
            height = int.from_bytes(data[i + 5:i + 7], "big")
            width = int.from_bytes(data[i + 7:i + 9], "big")
            return width, height
        i += 2 + length
    return None


def check_jpeg(data: bytes, max_pixels: int | None = None, part: str = "the 'image' part") -> tuple[int, int]:
    """(width, height) of a JPEG panorama from its headers alone, or :class:`ProtocolError`: empty (400),
    not a JPEG (415), no frame header (400), more than ``max_pixels`` (``robot.max_pixels``, 413),
    not 2:1 (422). ``part`` names the form part in the detail (e.g. ``"'frames' part 3"``)."""
    if not data:
        raise ProtocolError("invalid image", f"{part} is empty", 400)
    if not data.startswith(JPEG_MAGIC):
        raise ProtocolError("invalid image", f"{part} is not a JPEG (bad magic bytes); "
                            "send the panorama encoded as image/jpeg", 415)
    size = jpeg_size(data)
    if size is None or size[0] == 0 or size[1] == 0:
        raise ProtocolError("invalid image", f"{part}: the JPEG has no valid frame header (truncated or corrupt)",
                            400)
    w, h = size
    if max_pixels is not None and w * h > max_pixels:
        raise ProtocolError("image too large", f"{part}: the panorama is {w}x{h} = {w * h} pixels, more than "
                            f"robot.max_pixels = {max_pixels}; send it smaller (e.g. 960x480; the client's "
                            "robot.send_width does that)", 413)
    if not is_erp_shape(w, h):
        raise ProtocolError("invalid image", f"{part}: the panorama must be equirectangular with width = "
                            f"2 x height (+-{ASPECT_TOLERANCE_PX} px); got {w}x{h}", 422)
    return w, h


JPEG_SCALES = (8, 4, 2)  # libjpeg's DCT-domain reductions
_REDUCED_BITS = {1: 0, 2: 16, 4: 32, 8: 48}  # OpenCV: IMREAD_REDUCED_COLOR_s = IMREAD_COLOR | these bits


def jpeg_scale(width: int, height: int, need: tuple[int, int] | None) -> int:
    """The largest JPEG reduction (8, 4, 2, else 1) whose decoded image still covers ``need`` (W, H), the
    largest size the policy resizes the panorama to; ``None``: full size."""
    if need is None:
        return 1
    for s in JPEG_SCALES:
        if width // s >= need[0] and height // s >= need[1]:
            return s
    return 1


def decode_jpeg(data: bytes, max_pixels: int | None = None, part: str = "the 'image' part",
                scale: int = 1) -> np.ndarray:
    """JPEG bytes -> RGB uint8 (H, W, 3); raises :class:`ProtocolError` for anything else.

    The size is read from the frame header first (:func:`check_jpeg`): more than ``max_pixels``
    (``robot.max_pixels``) is a 413 and a wrong aspect ratio a 422, both before any pixel is decoded.
    ``scale`` 2, 4 or 8 decodes at that fraction of the size in the DCT domain (:func:`jpeg_scale`),
    ~2× cheaper than decoding in full and then shrinking."""
    import cv2

    w, h = check_jpeg(data, max_pixels, part)
    buf = np.frombuffer(data, dtype=np.uint8)
    rgb_flag = getattr(cv2, "IMREAD_COLOR_RGB", None)  # OpenCV >= 4.10 decodes straight to RGB
    if scale not in _REDUCED_BITS:
        raise ValueError(f"JPEG scale must be 1, 2, 4 or 8, got {scale}")
    img = cv2.imdecode(buf, (rgb_flag if rgb_flag is not None else cv2.IMREAD_COLOR) | _REDUCED_BITS[scale])
    tol = 0 if scale == 1 else 1  # a reduced odd size rounds either way
    if img is None or img.ndim != 3 or abs(img.shape[0] - h / scale) > tol or abs(img.shape[1] - w / scale) > tol:
        raise ProtocolError("invalid image", f"{part}: the JPEG could not be decoded (truncated or corrupt)", 400)
    return img if rgb_flag is not None else cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def exact_erp(rgb: np.ndarray) -> np.ndarray:
    """A W = 2H +- 1 panorama resized to exactly 2H x H (what the policy requires); 2:1 frames as they are."""
    from ..erp import resize

    h, w = rgb.shape[:2]
    return rgb if w == 2 * h else resize(rgb, 2 * h, h)


def encode_jpeg(rgb: np.ndarray, quality: int = 90) -> bytes:
    """RGB uint8 (H, W, 3) -> JPEG bytes."""
    import cv2

    arr = np.asarray(rgb)
    if arr.dtype != np.uint8 or arr.ndim != 3 or arr.shape[2] != 3:
        raise ValueError(f"expected an RGB uint8 image, got {arr.dtype} {arr.shape}")
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(arr, cv2.COLOR_RGB2BGR),
                           [int(cv2.IMWRITE_JPEG_QUALITY), int(quality)])
    if not ok:  # pragma: no cover - OpenCV only fails on invalid input
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def check_plan_response(obj: object) -> PlanResponse:
    """Validate a server's JSON answer (client side): H words, H uncertainties, 0 < E <= H."""
    resp = PlanResponse.model_validate(obj)
    h = len(resp.actions)
    if h == 0 or len(resp.uncertainty) != h or not 1 <= resp.execute <= h:
        raise ValueError(f"inconsistent plan: {h} actions, {len(resp.uncertainty)} uncertainties, "
                         f"execute={resp.execute}")
    return resp


"""VLM instruction generation and verification over any OpenAI-compatible chat endpoint.

The paper serves Qwen3.8-27B with vLLM; any server that implements ``POST {base_url}/chat/completions``
with image content parts works. Base URL, model and the API-key environment variable come from
``data.vlm``; prompts from ``configs/prompts/instructions.yaml``. Requests are rate limited
(requests per minute) and retried with exponential backoff on timeouts, 429 and 5xx.
"""

from __future__ import annotations

import base64
import json
import os
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import yaml

from ..errors import ConfigError, ServerError
from .context import RouteContext
from .verify import CHECKS, CheckResult


def load_prompts(path: str | Path) -> dict[str, Any]:
    """Prompt file: a path, or a name relative to the shipped ``configs/`` folder."""
    from ..config.loader import presets_root

    p = Path(path)
    if not p.is_file():
        p = presets_root() / path
    if not p.is_file():
        raise ConfigError(f"prompt file not found: {path}", where="data.vlm.prompts",
                          fix="point data.vlm.prompts at a YAML file like configs/prompts/instructions.yaml")
    data = yaml.safe_load(p.read_text(encoding="utf-8")) or {}
    for key in ("system", "generate", "verify", "revise"):
        if key not in data:
            raise ConfigError(f"prompt file lacks '{key}'", where=str(p))
    return data


def jpeg_data_url(img: np.ndarray, quality: int = 85) -> str:
    import cv2

    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("could not JPEG-encode an image")
    return "data:image/jpeg;base64," + base64.b64encode(buf.tobytes()).decode("ascii")


class RateLimiter:
    def __init__(self, per_minute: float):
        self.interval = 60.0 / per_minute
        self._next = 0.0
        self._lock = threading.Lock()

    def wait(self) -> None:
        with self._lock:
            now = time.monotonic()
            delay = self._next - now
            self._next = max(now, self._next) + self.interval
        if delay > 0:
            time.sleep(delay)


class ChatClient:
    """Minimal OpenAI-compatible chat client (httpx) with retries and rate limiting."""

    def __init__(self, base_url: str, model: str, *, api_key: str | None = None, timeout_s: float = 120.0,
                 max_retries: int = 3, requests_per_minute: float = 60.0, backoff_s: float = 1.0,
                 transport: Any = None):
        import httpx

        self.base_url = base_url.rstrip("/")
        self.model = model
        self.max_retries = max_retries
        self.backoff_s = backoff_s
        self.limiter = RateLimiter(requests_per_minute)
        headers = {"Authorization": f"Bearer {api_key}"} if api_key else {}
        self._http = httpx.Client(timeout=timeout_s, headers=headers, transport=transport)
        self.calls = 0

    @classmethod
    def from_config(cls, vlm_cfg: Any, **kw: Any) -> ChatClient:
        key = os.environ.get(vlm_cfg.api_key_env) if vlm_cfg.api_key_env else None
        return cls(vlm_cfg.base_url, vlm_cfg.model, api_key=key, timeout_s=vlm_cfg.timeout_s,
                   max_retries=vlm_cfg.max_retries, requests_per_minute=vlm_cfg.requests_per_minute, **kw)

    def chat(self, system: str, text: str, images: list[np.ndarray] = (), *, max_tokens: int = 256) -> str:
        import httpx

        content: list[dict[str, Any]] = [{"type": "image_url", "image_url": {"url": jpeg_data_url(im)}}
                                         for im in images]
        content.append({"type": "text", "text": text})
        body = {"model": self.model, "temperature": 0.0, "max_tokens": max_tokens,
                "messages": [{"role": "system", "content": system}, {"role": "user", "content": content}]}
        url = f"{self.base_url}/chat/completions"
        last: str = ""
        attempts = 0
        for attempt in range(self.max_retries + 1):
            attempts += 1
            self.limiter.wait()
            try:
                self.calls += 1
                r = self._http.post(url, json=body)
            except httpx.HTTPError as exc:
                last = f"{type(exc).__name__}: {exc}"
            else:
                if r.status_code == 200:
                    try:
                        return str(r.json()["choices"][0]["message"]["content"]).strip()
                    except (KeyError, IndexError, TypeError, ValueError) as exc:
                        raise ServerError(f"unexpected chat response: {exc}", where=url,
                                          fix="use an OpenAI-compatible endpoint (e.g. vLLM's)") from exc
                last = f"HTTP {r.status_code}: {r.text[:200]}"
                if r.status_code not in (408, 429) and r.status_code < 500:
                    break  # a client error will not fix itself
            if attempt < self.max_retries:
                time.sleep(self.backoff_s * 2**attempt)
        raise ServerError(f"VLM request failed after {attempts} attempt(s): {last}", where=url,
                          fix="check data.vlm.base_url / model / the API key env var, and that the server is up")

    def close(self) -> None:
        self._http.close()


class SegmentImages(Protocol):
    """Frames for a segment: with the path marked (generation) or clean (verification), and compass."""

    def frames(self, ctx: RouteContext, index: int, *, overlay: bool) -> list[np.ndarray]: ...

    def compass(self, ctx: RouteContext, index: int) -> np.ndarray: ...


def _one_sentence(text: str) -> str:
    text = text.strip().strip('"').replace("\n", " ")
    return re.sub(r"\s+", " ", text)


@dataclass
class VlmGenerator:
    client: ChatClient
    images: SegmentImages
    prompts: dict[str, Any]
    name: str = "vlm"

    def _images(self, ctx: RouteContext, i: int, overlay: bool) -> list[np.ndarray]:
        seg = ctx.segments[i]
        ims = self.images.frames(ctx, i, overlay=overlay)
        if seg.kind in ("branching", "arrival"):
            ims = [*ims, self.images.compass(ctx, i)]
        return ims

    def generate(self, ctx: RouteContext, *, key: tuple = (), attempt: int = 0) -> list[str]:
        out = []
        for i, seg in enumerate(ctx.segments):
            prompt = self.prompts["generate"][seg.kind]
            out.append(_one_sentence(self.client.chat(self.prompts["system"], prompt, self._images(ctx, i, True))))
        return out

    def revise(self, ctx: RouteContext, index: int, sentences: list[str], reason: str, *, key: tuple = (),
               attempt: int = 1) -> str:
        prompt = self.prompts["revise"].format(check=reason, segment_text=sentences[index])
        return _one_sentence(self.client.chat(self.prompts["system"], prompt, self._images(ctx, index, True)))

    def refine(self, sentences: list[str]) -> list[str] | None:
        """The verified segments rewritten as one fluent instruction, one line per segment (so the
        pipeline can verify the refined text again, segment by segment); ``None`` when the answer does
        not have one line per segment. Without a ``refine`` prompt the segments stay as they are."""
        if "refine" not in self.prompts:
            return list(sentences)
        text = self.prompts["refine"].format(segment_text="\n".join(f"- {s}" for s in sentences),
                                             n_segments=len(sentences))
        answer = self.client.chat(self.prompts["system"], text, [], max_tokens=max(256, 64 * len(sentences)))
        return refined_lines(answer, len(sentences))


_BULLET = re.compile(r"^\s*(?:[-*\u2022]|\d+[.)])\s*")


def refined_lines(answer: str, n: int) -> list[str] | None:
    """One sentence per non-empty line of ``answer`` (bullets and numbering dropped), or ``None``
    when there are not exactly ``n`` of them."""
    lines = [_one_sentence(_BULLET.sub("", ln)) for ln in answer.strip().strip("`").splitlines()]
    lines = [ln for ln in lines if ln]
    return lines if len(lines) == n else None


_JSON = re.compile(r"\{.*\}", re.S)


def parse_verdict(text: str) -> tuple[bool, str]:
    """``{"pass": bool, "reason": str}`` (possibly inside prose or a code fence); else yes/no."""
    m = _JSON.search(text)
    if m:
        try:
            obj = json.loads(m.group(0))
            return bool(obj.get("pass")), str(obj.get("reason", ""))
        except (json.JSONDecodeError, AttributeError):
            pass
    t = text.strip().lower()
    if t.startswith(("yes", "pass")):
        return True, text
    return False, f"unparseable verdict: {text[:120]}"


@dataclass
class VlmVerifier:
    """The three checks asked of the VLM on clean frames and compass images (no overlays)."""

    client: ChatClient
    images: SegmentImages
    prompts: dict[str, Any]
    name: str = "vlm"

    def verify(self, ctx: RouteContext, sentences: list[str]) -> list[CheckResult]:
        out = []
        applies: dict[str, Callable[[str], bool]] = {"motion": lambda k: True,
                                                      "choice": lambda k: k == "branching",
                                                      "stop": lambda k: k == "arrival"}
        for i, (seg, text) in enumerate(zip(ctx.segments, sentences)):
            clean = self.images.frames(ctx, i, overlay=False)  # rendered once per segment, for every check
            compass = self.images.compass(ctx, i) if seg.kind in ("branching", "arrival") else None
            for check in CHECKS:
                if not applies[check](seg.kind):
                    out.append(CheckResult(check, i, True))
                    continue
                ims = clean if check == "motion" or compass is None else [*clean, compass]
                prompt = self.prompts["verify"][check].format(segment_text=text)
                ok, why = parse_verdict(self.client.chat(self.prompts["system"], prompt, ims, max_tokens=128))
                out.append(CheckResult(check, i, ok, why))
        return out

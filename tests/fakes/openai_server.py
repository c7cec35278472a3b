"""A fake OpenAI-compatible chat server (FastAPI on 127.0.0.1) for the VLM instruction path.

It follows the real wire format (``POST /v1/chat/completions`` with ``messages`` whose user content
holds ``image_url`` data URLs and a ``text`` part) and answers from a scripted rule table, so
tests can check what the client sent and exercise retries (the first ``fail_first`` calls get 429).
"""


import socket
import threading
import time
from collections.abc import Callable

FAKE_MODEL = "fake/qwen3.8-27b"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class FakeChatServer:
    def __init__(self, answer: Callable[[str, int], str], *, fail_first: int = 0, api_key: str | None = None):
        self.answer = answer
        self.fail_first = fail_first
        self.api_key = api_key
        self.requests: list[dict] = []
        self.port = free_port()
        self._server = None
        self._thread = None

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.port}/v1"

    def _app(self):
        from fastapi import FastAPI, Request
        from fastapi.responses import JSONResponse

        app = FastAPI()

        @app.post("/v1/chat/completions")
        async def chat(request: Request):
            body = await request.json()
            self.requests.append(body)
            if self.api_key and request.headers.get("authorization") != f"Bearer {self.api_key}":
                return JSONResponse({"error": {"message": "bad key"}}, status_code=401)
            if len(self.requests) <= self.fail_first:
                return JSONResponse({"error": {"message": "rate limited"}}, status_code=429)
            user = body["messages"][-1]["content"]
            text = next(p["text"] for p in user if p["type"] == "text")
            n_images = sum(1 for p in user if p["type"] == "image_url")
            return {"id": "x", "object": "chat.completion", "model": body["model"],
                    "choices": [{"index": 0, "finish_reason": "stop",
                                 "message": {"role": "assistant", "content": self.answer(text, n_images)}}]}

        return app

    def __enter__(self) -> "FakeChatServer":
        import uvicorn

        cfg = uvicorn.Config(self._app(), host="127.0.0.1", port=self.port, log_level="error")
        self._server = uvicorn.Server(cfg)
        self._thread = threading.Thread(target=self._server.run, daemon=True)
        self._thread.start()
        deadline = time.monotonic() + 10
        while not self._server.started:
            if time.monotonic() > deadline:
                raise RuntimeError("fake chat server did not start")
            time.sleep(0.02)
        return self

    def __exit__(self, *exc) -> None:
        self._server.should_exit = True
        self._thread.join(timeout=5)

import numpy as np
import pytest

from fakes.openai_server import FAKE_MODEL, FakeChatServer
from panovln_cli.errors import ServerError
from panovln_cli.instructions.pipeline import build_instruction
from panovln_cli.instructions.verify import ProgrammaticVerifier
from panovln_cli.instructions.vlm import ChatClient, VlmGenerator, VlmVerifier, load_prompts, parse_verdict


class FakeImages:
    def __init__(self):
        self.calls = []

    def frames(self, ctx, index, *, overlay):
        self.calls.append(("frames", index, overlay))
        return [np.full((24, 32, 3), 100 if overlay else 50, np.uint8)] * 2

    def compass(self, ctx, index):
        self.calls.append(("compass", index))
        return np.zeros((24, 64, 3), np.uint8)


def _answer(text, n_images):
    t = text.lower()
    if "json" in t:
        if "turn left" in t:  # the fake 'sees' that the route turns right
            return '```json\n{"pass": false, "reason": "the route turns right"}\n```'
        return '{"pass": true, "reason": "matches"}'
    if "failed a check" in t:
        return "Follow the hallway."
    if "several paths are visible" in t:
        return "At the junction, take the door on your right into the office."
    if "where to stop" in t:
        return "Stop near the brown desk in the office."
    if "combine these route segments" in t:
        return _refined(text)
    return '"Turn left and follow the hallway."'


def _segments_of(prompt):
    return [ln.strip()[2:] for ln in prompt.split("Segments:", 1)[1].splitlines() if ln.strip().startswith("- ")]


def _refined(prompt, first=None):
    """The refine answer: one numbered line per segment ("stop near" -> "stop by"); ``first``
    replaces the first line."""
    lines = [s.replace("Stop near", "Stop by") for s in _segments_of(prompt)]
    if first is not None:
        lines[0] = first
    return "\n".join(f"{i + 1}. {ln}" for i, ln in enumerate(lines))


def test_prompts_ship_and_parse():
    p = load_prompts("prompts/instructions.yaml")
    assert set(p["generate"]) == {"travel", "branching", "arrival"}
    assert set(p["verify"]) == {"motion", "choice", "stop"}


def test_parse_verdict():
    assert parse_verdict('{"pass": true}') == (True, "")
    assert parse_verdict('Sure: {"pass": false, "reason": "wrong room"}') == (False, "wrong room")
    assert parse_verdict("Yes.")[0] and not parse_verdict("banana")[0]


def test_vlm_generation_and_verification_end_to_end(ctx):
    images = FakeImages()
    prompts = load_prompts("prompts/instructions.yaml")
    with FakeChatServer(_answer, fail_first=1, api_key="sekret") as srv:
        client = ChatClient(srv.base_url, FAKE_MODEL, api_key="sekret", backoff_s=0.01, requests_per_minute=6000)
        gen = VlmGenerator(client, images, prompts)
        res = build_instruction(ctx, gen, [VlmVerifier(client, images, prompts), ProgrammaticVerifier()],
                                max_revisions=2)
    assert res.passed, res.failures
    # the first travel sentence said "turn left"; the VLM check failed it and it was revised locally
    assert res.revisions == 1 and res.failed_checks["motion"] >= 1
    # the kept text is the refinement, verified again
    assert res.refined and res.refine_failed_checks == {}
    assert "right" in res.text and "office" in res.text and "Stop by the brown desk" in res.text
    # what went over the wire: the model id, images as data URLs, a retry after the 429
    first = srv.requests[0]
    assert first["model"] == FAKE_MODEL
    parts = first["messages"][-1]["content"]
    assert any(p["type"] == "image_url" and p["image_url"]["url"].startswith("data:image/jpeg;base64,")
               for p in parts)
    assert srv.requests[0] == srv.requests[1]  # the 429 was retried with the same body
    # generation used path overlays, verification clean frames; compass only where it belongs
    assert ("frames", 0, True) in images.calls and ("frames", 0, False) in images.calls
    kinds = [s.kind for s in ctx.segments]
    assert all(kinds[c[1]] in ("branching", "arrival") for c in images.calls if c[0] == "compass")


def test_client_gives_up_with_a_clear_error():
    with FakeChatServer(_answer, fail_first=100) as srv:
        client = ChatClient(srv.base_url, FAKE_MODEL, max_retries=2, backoff_s=0.01, requests_per_minute=6000)
        with pytest.raises(ServerError) as e:
            client.chat("sys", "hi")
    assert "3 attempt(s)" in str(e.value) and "429" in str(e.value)


def test_client_does_not_retry_client_errors():
    with FakeChatServer(_answer, api_key="right") as srv:
        client = ChatClient(srv.base_url, FAKE_MODEL, api_key="wrong", max_retries=3, backoff_s=0.01)
        with pytest.raises(ServerError, match="401"):
            client.chat("sys", "hi")
        assert len(srv.requests) == 1


def _refine_run(ctx, answer, max_revisions):
    images = FakeImages()
    prompts = load_prompts("prompts/instructions.yaml")
    with FakeChatServer(answer) as srv:
        client = ChatClient(srv.base_url, FAKE_MODEL, backoff_s=0.01, requests_per_minute=6000)
        gen = VlmGenerator(client, images, prompts)
        res = build_instruction(ctx, gen, [VlmVerifier(client, images, prompts), ProgrammaticVerifier()],
                                max_revisions=max_revisions)
        refine_prompts = [r["messages"][-1]["content"][-1]["text"] for r in srv.requests
                          if "combine these route segments" in r["messages"][-1]["content"][-1]["text"].lower()]
    return res, refine_prompts


def test_refined_text_failing_verification_is_not_kept(ctx):
    """Issue 16 item 14: the refinement is verified again; a refined segment that fails is revised
    locally (§3.3), and when it cannot be fixed the sample is discarded (Appendix A)."""
    def answer(text, n_images):
        if "combine these route segments" in text.lower():  # the refinement breaks the first segment
            return _refined(text, first="Turn left and walk down the hallway.")
        if "failed a check" in text.lower():
            return "Walk down the hallway." if "walk down" in text.lower() else "Follow the hallway."
        if "describe the movement" in text.lower():  # travel generation, right the first time
            return "Follow the hallway."
        return _answer(text, n_images)

    res, prompts = _refine_run(ctx, answer, max_revisions=0)
    assert len(prompts) == 1 and "exactly 3 lines" in prompts[0]
    assert not res.passed and res.failed_stage == "refine" and not res.refined
    assert res.refine_failed_checks.get("motion", 0) >= 1 and res.failed_checks == {}

    res, _ = _refine_run(ctx, answer, max_revisions=2)  # revised locally, re-verified, kept
    assert res.passed and res.refined and res.failed_stage is None
    assert "turn left" not in res.text.lower() and res.sentences[0] == "Walk down the hallway."
    assert "Stop by the brown desk" in res.text


def test_refinement_not_aligned_to_segments_is_discarded(ctx):
    def answer(text, n_images):
        if "combine these route segments" in text.lower():  # one paragraph, not one line per segment
            return "Follow the hallway, take the door on your right and stop by the brown desk."
        if "describe the movement" in text.lower():  # travel generation, right the first time
            return "Follow the hallway."
        return _answer(text, n_images)

    res, _ = _refine_run(ctx, answer, max_revisions=2)
    assert not res.passed and res.failed_stage == "refine" and res.refine_failed_checks == {"refine": 1}


def test_refined_lines_parse():
    from panovln_cli.instructions.vlm import refined_lines

    assert refined_lines("1. Go ahead.\n\n2) Turn right.\n- Stop.", 3) == ["Go ahead.", "Turn right.", "Stop."]
    assert refined_lines("Go ahead and turn right, then stop.", 3) is None

"""Batched serving (robot.max_batch, robot.batch_wait_ms): concurrent sessions' requests run as one
policy call and get the answers they get alone; the batcher's bounds; failures stay per request."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest
from robot_helpers import LiveServer, ScriptedPolicy, erp

from panovln_cli.config import load_config
from panovln_cli.policy.base import one_hot_plan
from panovln_cli.robot.protocol import PlanRequest, ProtocolError, encode_jpeg
from panovln_cli.robot.service import PlanService

CHECKPOINT = Path(__file__).resolve().parents[2] / "checkpoints" / "tiny-synthetic"


def _cfg(*overrides: str):
    return load_config(None, list(overrides)).config


def _req(session: str, step: int = 0, reset: bool = True, instruction: str = "go to the kitchen") -> PlanRequest:
    return PlanRequest(instruction=instruction, session=session, reset=reset, step=step)


def _wait_for(cond, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, "timed out waiting for the batcher"
        time.sleep(0.002)


class Gate:
    """Wraps a policy: its call number ``at`` (0-based) blocks until ``open()``, so requests queue up
    behind it."""

    def __init__(self, inner, at: int = 0):
        self.at = at
        self.inner = inner
        self.name = getattr(inner, "name", "gated")
        self.horizon = getattr(inner, "horizon", 18)
        self.needs_observation = True
        self.entered = threading.Event()
        self._open = threading.Event()
        self.batches: list[list[str]] = []  # episode ids per policy call
        if hasattr(inner, "plan_batch"):
            self.plan_batch = self._plan_batch

    def open(self) -> None:
        self._open.set()

    def _hold(self, inputs) -> None:
        self.batches.append([i.episode_id for i in inputs])
        if len(self.batches) == self.at + 1:
            self.entered.set()
            assert self._open.wait(30), "gate never opened"

    def reset(self, episode=None, sim=None) -> None:
        self.inner.reset(episode=episode, sim=sim)

    def plan(self, inp):
        self._hold([inp])
        return self.inner.plan(inp)

    def _plan_batch(self, inputs):
        self._hold(inputs)
        return self.inner.plan_batch(inputs)


class BatchScripted(ScriptedPolicy):
    """A scripted policy with ``plan_batch``; its plan depends on the session and fails for 'bad' ones."""

    def __init__(self):
        super().__init__()
        self.batch_sizes: list[int] = []

    def plan(self, inp):
        self.inputs.append(inp)
        if inp.instruction == "fail":
            raise RuntimeError(f"injected failure of {inp.episode_id}")
        k = int(inp.episode_id.split("#")[0][1:]) % 4
        return one_hot_plan([k] * 18, 0.9)

    def plan_batch(self, inputs):
        self.batch_sizes.append(len(inputs))
        if any(i.instruction == "fail" for i in inputs):
            raise RuntimeError("injected failure of one sample")
        return [self.plan(i) for i in inputs]


def _start_in_order(svc: PlanService, threads: list[threading.Thread]) -> None:
    """Start the threads one by one, each once the previous one's request is queued."""
    base = svc.pending()
    for k, t in enumerate(threads):
        t.start()
        _wait_for(lambda k=k: svc.pending() >= base + k + 1)


def _fire(svc: PlanService, reqs: list[tuple[PlanRequest, np.ndarray]]) -> tuple[list, list[threading.Thread]]:
    out: list = [None] * len(reqs)

    def one(k: int) -> None:
        try:
            out[k] = svc.plan(*reqs[k])
        except Exception as exc:  # noqa: BLE001 - the test inspects it
            out[k] = exc

    threads = [threading.Thread(target=one, args=(k,), daemon=True) for k in range(len(reqs))]
    return out, threads


def test_batcher_respects_max_batch_one_request_per_session_and_arrival_order():
    pol = Gate(BatchScripted())
    svc = PlanService(pol, _cfg("robot.max_batch=4", "robot.batch_wait_ms=0"))
    first, rest = (_req("s0"), erp()), [(_req(f"s{k}"), erp(seed=k)) for k in range(1, 10)]
    out, threads = _fire(svc, [first])
    threads[0].start()
    assert pol.entered.wait(20)
    # while the first call runs, 9 more sessions and a second request of s1 queue up
    late, late_threads = _fire(svc, rest)
    _start_in_order(svc, late_threads)  # a known arrival order
    dup, dup_threads = _fire(svc, [(_req("s1", step=4, reset=False), erp(seed=11))])
    dup_threads[0].start()
    _wait_for(lambda: svc.pending() == 10)
    pol.open()
    for t in threads + late_threads + dup_threads:
        t.join(30)
    log = svc.batch_log()
    assert [b.sessions for b in log] == [("s0",), ("s1", "s2", "s3", "s4"), ("s5", "s6", "s7", "s8"),
                                          ("s9", "s1")]
    assert [b.closed for b in log] == ["wait", "full", "full", "wait"] and log[1].left_waiting == 6
    assert all(b.size <= 4 for b in log) and pol.inner.batch_sizes == [4, 4, 2]
    for k, r in enumerate([*out, *late]):
        assert r.session == f"s{k}" and r.actions == [["stop", "forward", "left", "right"][k % 4]] * 18
    assert dup[0].session == "s1"
    # the repeat of s1 planned on the state its first request left (not beside it)
    assert len(pol.inner.inputs[-1].history) == 2 and svc._sessions["s1"].step == 4


def test_a_lone_request_waits_at_most_batch_wait_ms():
    pol = BatchScripted()
    svc = PlanService(pol, _cfg("robot.max_batch=8", "robot.batch_wait_ms=20"))
    assert svc.plan(_req("s1"), erp()).actions[0] == "forward"
    (rec,) = svc.batch_log()
    assert rec.sessions == ("s1",) and rec.closed == "wait" and rec.left_waiting == 0
    # it waited for company for batch_wait_ms, then ran alone: only scheduling noise on top
    assert 0.020 <= rec.waited_s < 0.020 + 1.0
    assert pol.batch_sizes == []  # a lone request is a plain plan() call
    # max_batch = 1 switches batching off: every request is full at once and never waits
    off = PlanService(BatchScripted(), _cfg("robot.max_batch=1", "robot.batch_wait_ms=500"))
    off.plan(_req("s1"), erp())
    (rec,) = off.batch_log()
    assert rec.closed == "full" and rec.waited_s < 0.5


def test_bad_inputs_and_a_failing_sample_fail_alone_in_their_batch():
    pol = Gate(BatchScripted(), at=2)
    svc = PlanService(pol, _cfg("robot.max_batch=8", "robot.batch_wait_ms=0"))
    assert svc.plan(_req("s1"), erp()).session == "s1"
    assert svc.plan(_req("s2"), erp()).session == "s2"
    before = svc._sessions["s1"]
    frames, step = list(before.history.frames), before.step
    out, threads = _fire(svc, [(_req("s3"), erp())])
    threads[0].start()
    assert pol.entered.wait(20)
    reqs = [(_req("s1", step=4, reset=False, instruction="go to the kitchen"), erp(seed=1)),  # fine
            (_req("s2", step=0, reset=True, instruction="fail"), erp(seed=2)),  # the policy raises on it
            (_req("ghost", step=4, reset=False), erp(seed=3)),  # 404: unknown session
            (_req("s5"), erp(seed=5))]  # fine
    late, late_threads = _fire(svc, reqs)
    _start_in_order(svc, late_threads)
    pol.open()
    for t in threads + late_threads:
        t.join(30)
    assert out[0].session == "s3"
    ok1, failed, ghost, ok5 = late
    assert ok1.session == "s1" and ok5.session == "s5"
    assert isinstance(failed, RuntimeError) and "s2#" in str(failed)
    assert isinstance(ghost, ProtocolError) and ghost.status == 404
    # the batch ran the three valid requests once together, then each alone after the failure
    assert svc.batch_log()[-1].sessions == ("s1", "s2", "s5")
    assert pol.inner.batch_sizes == [3]
    # the failed reset of s2 kept its old trial; s1 advanced on its own history
    assert svc._sessions["s2"].instruction == "go to the kitchen" and svc._sessions["s2"].step == 0
    after = svc._sessions["s1"]
    assert after.step == 4 and len(after.history) == len(frames) + 1
    assert all(a is b for a, b in zip(after.history.frames, frames)) and step == 0


def test_batched_calls_with_frames_build_the_histories_they_build_alone():
    """Requests carrying 'frames' (the observations between two calls) in one batch: each session's
    history gains its frames then its image, as alone; a wrong count fails alone (422)."""

    def run(max_batch: int):
        pol = Gate(BatchScripted(), at=4)
        svc = PlanService(pol, _cfg(f"robot.max_batch={max_batch}", "robot.batch_wait_ms=0"))
        for k in range(1, 5):
            svc.plan(_req(f"s{k}"), erp(seed=k))
        _, threads = _fire(svc, [(_req("s0"), erp(seed=9))])
        threads[0].start()
        assert pol.entered.wait(20)
        reqs = [(_req(f"s{k}", step=4, reset=False), erp(seed=10 + k), [erp(seed=20 + 3 * k + j) for j in range(3)])
                for k in (1, 2, 3)]
        reqs.append((_req("s4", step=4, reset=False), erp(seed=14), [erp(seed=40)]))  # needs 3: 422
        late, late_threads = _fire(svc, reqs)
        _start_in_order(svc, late_threads)
        pol.open()
        for t in threads + late_threads:
            t.join(30)
        assert isinstance(late[3], ProtocolError) and late[3].status == 422 and "needs 3" in late[3].detail
        assert svc._sessions["s4"].step == 0 and len(svc._sessions["s4"].history) == 1
        hist = {s: svc._sessions[s].history for s in ("s1", "s2", "s3")}
        return late[:3], hist, pol.inner.batch_sizes

    alone, h_alone, sizes_alone = run(1)
    batched, h_batched, sizes = run(4)
    assert sizes_alone == [] and sizes == [3]  # the three valid requests shared one call
    for a, b in zip(alone, batched):
        assert a.actions == b.actions and a.execute == b.execute and a.warnings is None is b.warnings
    for s in h_alone:
        assert len(h_alone[s]) == len(h_batched[s]) == 5  # start + 3 frames + image: one per executed action
        for x, y in zip(h_alone[s].frames, h_batched[s].frames):
            np.testing.assert_array_equal(x, y)


def test_policies_without_plan_batch_are_looped_in_arrival_order():
    inner = ScriptedPolicy([[1] * 18, [2] * 18, [3] * 18])
    pol = Gate(inner)
    assert not hasattr(pol, "plan_batch")
    svc = PlanService(pol, _cfg("robot.max_batch=8", "robot.batch_wait_ms=0"))
    out, threads = _fire(svc, [(_req("s0"), erp())])
    threads[0].start()
    assert pol.entered.wait(20)
    late, late_threads = _fire(svc, [(_req(f"s{k}"), erp(seed=k)) for k in (1, 2)])
    _start_in_order(svc, late_threads)
    pol.open()
    for t in threads + late_threads:
        t.join(30)
    assert svc.batch_log()[-1].sessions == ("s1", "s2")
    assert [r.actions[0] for r in [*out, *late]] == ["forward", "left", "right"]
    assert inner.resets == 3 and [i.episode_id.split("#")[0] for i in inner.inputs] == ["s0", "s1", "s2"]


@pytest.fixture(scope="module")
def tiny_policy():
    pytest.importorskip("torch")
    from panovln_cli.policy.model import PanoVLNPolicy

    if (CHECKPOINT / "panovln_policy.json").is_file():
        return PanoVLNPolicy.from_pretrained(str(CHECKPOINT))
    from panovln_cli.policy.base import make_policy

    return make_policy("panovln", load_config("base/cpu", []).config)


def _session_calls(n_sessions: int, n_calls: int):
    """Per session: (instruction, [(step, reset, jpeg, frames)]) with distinct images and instructions;
    4 actions between calls, so each later call carries the 3 observations before its image."""
    plans = []
    for s in range(n_sessions):
        instr = "walk to the kitchen" + " and turn left" * s
        calls = [(4 * k, k == 0, encode_jpeg(erp(64, seed=100 * s + 4 * k)),
                  [encode_jpeg(erp(64, seed=100 * s + 4 * k - j)) for j in (3, 2, 1)] if k else [])
                 for k in range(n_calls)]
        plans.append((instr, calls))
    return plans


def test_concurrent_sessions_get_the_answers_they_get_alone(tiny_policy):
    """N sessions fire their calls (with 'frames') concurrently over HTTP (live uvicorn); the batched
    answers equal the unbatched server's (max_batch = 1) answers: same actions and E, uncertainties
    within tolerance."""
    from panovln_cli.robot.plan_client import PlanClient
    from panovln_cli.robot.server import create_app

    n, calls = 4, 3
    script = _session_calls(n, calls)

    def run(max_batch: int, gate: Gate | None):
        cfg = load_config("base/cpu", [f"robot.max_batch={max_batch}", "robot.batch_wait_ms=5"]).config
        tiny_policy.reset()  # forget every cached history feature
        pol = gate or tiny_policy
        svc = PlanService(pol, cfg, model_id="tiny")
        answers: dict[int, list] = {}
        errors: list[BaseException] = []
        with LiveServer(create_app(pol, cfg, service=svc)) as srv:
            def session(s: int) -> None:
                client = PlanClient(srv.url, timeout_s=60)
                try:
                    instr, steps = script[s]
                    answers[s] = [client.plan(jpeg, instruction=instr, session=f"robot{s}", reset=reset, step=step,
                                              frames=frames)
                                  for step, reset, jpeg, frames in steps]
                except BaseException as exc:  # noqa: BLE001 - reported by the test thread
                    errors.append(exc)
                finally:
                    client.close()

            threads = [threading.Thread(target=session, args=(s,), daemon=True) for s in range(n)]
            for t in threads:
                t.start()
            if gate is not None:  # hold the first call until every other session's first request waits
                assert gate.entered.wait(60)
                _wait_for(lambda: len(gate.batches[0]) + svc.pending() == n, timeout=60)
                gate.open()
            for t in threads:
                t.join(120)
        assert not errors, errors
        return answers, svc.batch_log()

    alone, alone_log = run(1, None)
    assert all(b.size == 1 for b in alone_log) and len(alone_log) == n * calls
    gate = Gate(tiny_policy)
    batched, log = run(4, gate)
    assert max(len(b) for b in gate.batches) > 1  # sessions really shared calls
    assert all(b.size <= 4 for b in log) and sum(b.size for b in log) == n * calls
    for s in range(n):
        for a, b in zip(alone[s], batched[s]):
            assert a.actions == b.actions and a.execute == b.execute and a.session == b.session
            assert a.warnings == b.warnings == ()  # every call sent its frames
            np.testing.assert_allclose(b.uncertainty, a.uncertainty, atol=1e-4, rtol=1e-4)

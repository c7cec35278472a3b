"""Batched evaluation (eval.batch): K episodes in flight, one batched policy call per round, the
records of the unbatched run (tiny PanoVLN policy and the reference policies)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from eval_fakes import PlaneSim, episodes, make_episode, patch_evaluation

from panovln_cli.cge import CGE, RandomK
from panovln_cli.config import load_config
from panovln_cli.errors import ConfigError
from panovln_cli.evaluation import evaluate as ev
from panovln_cli.evaluation.batched import run_batched
from panovln_cli.evaluation.runner import EpisodeRunner, run_episodes
from panovln_cli.policy.reference import ForwardPolicy, OraclePolicy, RandomPolicy
from panovln_cli.rundir import read_records
from panovln_cli.sim.base import Observation

CHECKPOINT = Path(__file__).resolve().parents[2] / "checkpoints" / "tiny-synthetic"
TIMING = ("elapsed_s", "render_s")


class PatternSim(PlaneSim):
    """PlaneSim whose panoramas depend on the scene and the pose, so the policy sees where it is."""

    def render_erp(self, height=None, *, depth=True, state=None):
        self.renders += 1
        h = height or 16
        s = state or self._state
        yaw, (x, _, z) = s.heading, s.position
        lon = (np.arange(2 * h) + 0.5) / (2 * h) * 2 * math.pi + yaw
        lat = (np.arange(h) + 0.5) / h
        scene = int(str(self._scene)[-1]) if self._scene else 0
        r = 127 + 120 * np.sin(lon * (1 + scene))[None, :] * lat[:, None]
        g = np.broadcast_to(127 + 120 * np.cos(lon + x)[None, :], (h, 2 * h))
        b = np.broadcast_to(127 + 120 * np.sin(3 * lat + z)[:, None], (h, 2 * h))
        rgb = np.stack([r, g, b], axis=-1).clip(0, 255).astype(np.uint8)
        d = np.full((h, 2 * h), 2.0 + abs(float(x)), np.float32) if depth else None
        return Observation(rgb, d, "erp")


def strip(rec: dict) -> dict:
    out = {k: v for k, v in rec.items() if k not in TIMING}
    out["plans"] = [{k: v for k, v in p.items() if k not in ("latency_s", "uncertainty", "stop_q")} for p in rec["plans"]]
    return out


def assert_same_records(a: dict, b: dict, atol: float = 1e-4) -> None:
    assert sorted(a) == sorted(b)
    for k, rec in a.items():
        assert strip(rec) == strip(b[k]), k  # same actions, positions, plans, metrics
        for pa, pb in zip(rec["plans"], b[k]["plans"]):
            np.testing.assert_allclose(pa["uncertainty"], pb["uncertainty"], atol=atol, rtol=1e-4)
            assert ("stop_q" in pa) == ("stop_q" in pb)
            np.testing.assert_allclose(pa.get("stop_q", 0.0), pb.get("stop_q", 0.0), atol=atol, rtol=1e-4)


def collect(runner, eps, batch):
    recs = {}
    n = run_episodes(runner, eps, lambda r: recs.__setitem__(r["episode_id"], r), batch=batch)
    assert n == len(eps)
    return recs


@pytest.fixture(scope="module")
def tiny_policy():
    pytest.importorskip("torch")
    if not (CHECKPOINT / "panovln_policy.json").is_file():
        pytest.skip("the shipped checkpoint is not in this tree")
    from panovln_cli.policy.model import PanoVLNPolicy

    return PanoVLNPolicy.from_pretrained(str(CHECKPOINT))


def _cfg(*over):
    return load_config("base/cpu", ["eval.max_steps=40", "sim.erp_height=32", *over]).config


@pytest.mark.parametrize("strategy", [CGE(1.2, 4), RandomK(1, None, 3)], ids=["cge", "random-k"])
def test_tiny_policy_batched_records_equal_unbatched(tiny_policy, strategy):
    cfg = _cfg()
    eps = episodes(5)  # three scenes, so episodes in flight switch the simulator's scene
    one = collect(EpisodeRunner(PatternSim(), tiny_policy, strategy, cfg), eps, 1)
    sim = PatternSim()
    many = collect(EpisodeRunner(sim, tiny_policy, strategy, cfg), eps, 3)
    assert_same_records(one, many)
    assert sum(len(r["plans"]) for r in many.values()) > len(eps)  # several calls per episode
    if isinstance(strategy, RandomK):  # episodes finish in different rounds: slots are refilled mid-run
        assert len({len(r["plans"]) for r in one.values()}) > 1


def test_batched_calls_are_one_plan_batch_per_round(tiny_policy):
    calls = []
    orig = tiny_policy.plan_batch

    class Spy:
        name, horizon, needs_observation = tiny_policy.name, tiny_policy.horizon, True
        needs_depth = False

        def reset(self, episode=None, sim=None):
            tiny_policy.reset(episode, sim)

        def plan(self, inp):
            return tiny_policy.plan(inp)

        def plan_batch(self, inputs):
            calls.append(len(inputs))
            return orig(inputs)

    recs = collect(EpisodeRunner(PatternSim(), Spy(), CGE(), _cfg()), episodes(4), 4)
    assert calls[0] == 4 and max(calls) == 4
    assert sum(calls) == sum(len(r["plans"]) for r in recs.values())


@pytest.mark.parametrize("make", [
    lambda c: OraclePolicy(c), lambda c: RandomPolicy(c, seed=5), lambda c: ForwardPolicy(c, max_forward=12),
], ids=["oracle", "random", "forward"])
def test_reference_policies_without_plan_batch_give_the_same_records(make):
    cfg = load_config(None, ["eval.max_steps=60"]).config
    eps = episodes(5)
    one = collect(EpisodeRunner(PlaneSim(), make(cfg), RandomK(1, None, 1), cfg), eps, 1)
    many = collect(EpisodeRunner(PlaneSim(), make(cfg), RandomK(1, None, 1), cfg), eps, 4)
    assert_same_records(one, many, atol=0.0)


def test_run_batched_rejects_batch_0():
    cfg = load_config(None, []).config
    with pytest.raises(ValueError, match="batch"):
        run_batched(EpisodeRunner(PlaneSim(), ForwardPolicy(cfg), CGE(), cfg), episodes(2), lambda r: None, batch=0)


def test_eval_batch_0_is_a_config_error():
    with pytest.raises(ConfigError, match="eval.batch"):
        load_config(None, ["eval.batch=0"])


@pytest.fixture
def fake(monkeypatch):
    eps = episodes(6)
    patch_evaluation(monkeypatch, eps, PatternSim)
    return eps


def test_batched_evaluate_resumes_and_shards_like_unbatched(fake, tiny_policy, tmp_path, monkeypatch):
    monkeypatch.setattr(ev, "build_policy", lambda cfg: tiny_policy)
    over = ["policy.name=panovln", "eval.max_steps=30", "sim.erp_height=32", "cge.strategy=cge"]
    ref = ev.evaluate(load_config("base/cpu", [*over, "eval.batch=1"]), tmp_path / "one")
    # a batched run killed after 3 episodes and resumed with another batch size
    ev.evaluate(load_config("base/cpu", [*over, "eval.batch=4", "bench.episodes=3"]), tmp_path / "b")
    res = ev.evaluate(load_config("base/cpu", [*over, "eval.batch=2"]), tmp_path / "b")
    assert res.summary.to_json() | {"run": ""} == ref.summary.to_json() | {"run": ""}
    # two ranks, each batching its shard
    for rank in (0, 1):
        ev.evaluate(load_config("base/cpu", [*over, "eval.batch=3"]), tmp_path / "ranks",
                    environ={"RANK": str(rank), "WORLD_SIZE": "2"})
    assert_same_records(read_records(tmp_path / "one"), read_records(tmp_path / "ranks"))


def _walled_room_sim(cfg):
    """A 6 m room with coloured walls and a wall in the middle (agents collide, slide, get stuck)."""
    pytest.importorskip("embreex")
    import trimesh

    from panovln_cli.sim.mesh import MeshSimulator
    from panovln_cli.sim.scene import from_trimesh

    def box(ext, c, col):
        b = trimesh.creation.box(extents=ext)
        b.apply_translation(c)
        b.visual.face_colors = [*col, 255]
        return b

    parts = [box([6.2, 0.1, 6.2], [0, -0.05, 0], (120, 100, 80)), box([6.2, 0.1, 6.2], [0, 2.55, 0], (250, 250, 250)),
             box([6.2, 2.5, 0.1], [0, 1.25, -3.05], (200, 60, 60)), box([6.2, 2.5, 0.1], [0, 1.25, 3.05], (60, 200, 60)),
             box([0.1, 2.5, 6.0], [-3.05, 1.25, 0], (60, 60, 200)), box([0.1, 2.5, 6.0], [3.05, 1.25, 0], (200, 200, 60)),
             box([0.1, 2.5, 3.5], [0.8, 1.25, -1.3], (160, 160, 160))]
    sim = MeshSimulator(cfg.sim)
    sim.load_mesh(from_trimesh(trimesh.Scene(parts)), "room")
    return sim


def test_tiny_policy_on_the_mesh_sim_batched_and_memoised_equals_rendering_every_frame(tiny_policy, monkeypatch):
    """On the embedded simulator: frames memoised by pose (and batched) give the records of rendering
    every requested frame one episode at a time (the reference), with fewer renders."""
    from panovln_cli.evaluation import runner as runner_mod

    cfg = _cfg("eval.max_steps=30")
    eps = []
    for i in range(4):
        ep = make_episode(i, scene="room", start=(-1.5 + 0.6 * i, 0.0, 1.0 + 0.3 * i),
                          goal=(2.0, 0.0, -2.0 + 0.5 * i), heading=0.7 * i)
        eps.append(ep)
    monkeypatch.setattr(runner_mod, "POSE_CACHE_BYTES", 0)  # the reference: every requested frame rendered
    ref = collect(EpisodeRunner(_walled_room_sim(cfg), tiny_policy, CGE(1.2, 4), cfg), eps, 1)
    monkeypatch.undo()
    one = collect(EpisodeRunner(_walled_room_sim(cfg), tiny_policy, CGE(1.2, 4), cfg), eps, 1)
    many = collect(EpisodeRunner(_walled_room_sim(cfg), tiny_policy, CGE(1.2, 4), cfg), eps, 3)
    assert sum(r["renders"] for r in one.values()) < sum(r["renders"] for r in ref.values())
    assert sum(r["collisions"] for r in ref.values()) > 0
    for k in ref:  # one episode at a time: bit-identical frames, so bit-identical records
        one[k]["renders"] = many[k]["renders"] = ref[k]["renders"]
        assert strip(one[k]) == strip(ref[k]), k
        assert [p["uncertainty"] for p in one[k]["plans"]] == [p["uncertainty"] for p in ref[k]["plans"]], k
    assert_same_records(ref, many)

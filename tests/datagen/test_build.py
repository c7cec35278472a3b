"""End-to-end decision-centric data on a small procedural house (the real simulator, no fakes)."""

import json

import numpy as np
import pytest

from panovln_cli.bench.format import read_episodes
from panovln_cli.config import load_config
from panovln_cli.datagen.dataset import build_dataset, turn_histogram
from panovln_cli.routes.branching import turn_angles_deg

OVR = ["data.scenes=1", "data.routes_per_scene=3", "data.baseline_routes_per_scene=4", "data.seed=0"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("bd")
    cfg = load_config("base/cpu", OVR).config
    report = build_dataset(cfg, out)
    return cfg, out, report


def test_dataset_layout_and_report(built):
    cfg, out, report = built
    assert (out / "episodes/train/train.json.gz").exists() and (out / "episodes/train/train_gt.json.gz").exists()
    assert (out / "samples/train.jsonl").exists() and (out / "turn_angles.png").stat().st_size > 5000
    stats = json.loads((out / "stats.json").read_text())
    assert stats["kept"] == report["kept"] >= 1
    assert stats["candidates"] >= stats["kept"] + sum(stats["rejected"].values()) - 1
    assert "branching_per_10m" in stats and "baseline_branching_per_10m" in stats
    assert set(stats["turns"]) >= {"labels", "counts", "fraction", "share_45_180"}
    assert stats["area_agreement"]["ari"] > 0.5  # segmentation vs the sidecar's true rooms


def test_every_kept_route_is_verified_and_replays(built):
    cfg, out, report = built
    eps = read_episodes(out / "episodes/train/train.json.gz")
    assert len(eps) == report["kept"]
    from panovln_cli.sim.base import make_simulator

    sim = make_simulator(cfg.sim, scenes_dir=str(out / "scenes"))
    for ep in eps:
        assert ep.extra["branching_points"] >= cfg.data.min_branching_points
        assert ep.instruction_text and ep.gt_actions[-1] == 0
        sim.load_scene(ep.scene_id)
        sim.reset(ep.start_position, ep.start_rotation)
        for a in ep.gt_actions[:-1]:
            sim.step(a)
        assert sim.geodesic_distance(sim.get_state().position, ep.goal_position) < 0.5
    samples = [json.loads(line) for line in (out / "samples/train.jsonl").read_text().splitlines()]
    ids = {e.episode_id for e in eps}
    assert samples and all(s["episode_id"] in ids for s in samples)
    first = [s["state"] for s in samples if s["episode_id"] == eps[0].episode_id]
    assert first[:2] == [0, 6]  # the stride-6 grid of §3.3


def test_resume_skips_finished_scenes_and_is_deterministic(built, tmp_path):
    cfg, out, report = built
    again = build_dataset(cfg, out)  # everything done: nothing recomputed, same numbers
    assert again["kept"] == report["kept"] and again["branching_per_10m"] == report["branching_per_10m"]
    build_dataset(cfg, tmp_path / "fresh")
    a = (out / "episodes/train/train.json.gz").read_bytes()
    b = (tmp_path / "fresh/episodes/train/train.json.gz").read_bytes()
    assert a == b


def test_turn_angles_and_histogram():
    pts = [np.array([0, 0, 0.0]), np.array([2, 0, 0.0]), np.array([2, 0, 2.0]), np.array([0, 0, 2.0])]
    assert np.allclose(turn_angles_deg(pts), [90.0, 90.0])
    h = turn_histogram([10.0, 31.0, 50.0, 179.0, 180.0])
    assert h["turns_ge_30"] == 4 and h["counts"][0] == 1 and h["counts"][-1] == 2
    assert h["share_45_180"] == 0.75


def test_rewrite_mode_regenerates_and_verifies(built, tmp_path):
    from panovln_cli.datagen.rewrite import rewrite_episodes

    cfg, out, report = built
    res = rewrite_episodes(cfg, out / "episodes/train/train.json.gz", out / "scenes", tmp_path / "rw.json.gz")
    assert res["episodes"] == report["kept"] and res["kept"] >= 1
    eps = read_episodes(tmp_path / "rw.json.gz")
    assert all(e.extra["original_instruction"] for e in eps)
    assert all(e.instruction_text for e in eps)


class _BadRefine:
    """Template generator + a refine whose first line says a turn the route never makes and a revise
    that cannot fix it: every refined text fails re-verification."""

    def __init__(self, seed):
        from panovln_cli.instructions.template import TemplateGenerator

        self.base = TemplateGenerator(seed)
        self.name = "bad-refine"
        self.generate = self.base.generate

    def revise(self, ctx, index, sentences, reason, *, key=(), attempt=1):
        return sentences[index]

    def refine(self, sentences):
        return ["Turn around and then turn around again."] + list(sentences[1:])


def test_refined_text_failing_verification_is_discarded_and_counted(built, monkeypatch, tmp_path):
    """Issue 16 item 14: build-data and rewrite keep only texts that passed the three checks after
    the refinement; the rest are counted as ``refined_instruction`` rejections."""
    import panovln_cli.datagen.build as build_mod
    import panovln_cli.datagen.rewrite as rewrite_mod
    from panovln_cli.datagen.rewrite import rewrite_episodes
    from panovln_cli.instructions.semantics import Semantics
    from panovln_cli.instructions.verify import ProgrammaticVerifier
    from panovln_cli.sim.base import make_simulator

    cfg, out, report = built
    assert report["rejected"].get("refined_instruction", 0) == 0  # the template generator never refines
    assert report["refined_instruction_check_failures"] == {}

    def gen(cfg_, sim, seed):
        return _BadRefine(seed), [ProgrammaticVerifier()]

    monkeypatch.setattr(rewrite_mod, "_generator", gen)
    res = rewrite_episodes(cfg, out / "episodes/train/train.json.gz", out / "scenes", tmp_path / "rw.json.gz")
    assert res["kept"] == 0 and res["rejected"]["refined_instruction"] >= 1
    assert read_episodes(tmp_path / "rw.json.gz") == []

    monkeypatch.setattr(build_mod, "_generator", gen)
    ep = read_episodes(out / "episodes/train/train.json.gz")[0]
    sim = make_simulator(cfg.sim, scenes_dir=str(out / "scenes"))
    try:
        sim.load_scene(ep.scene_id)
        scene = build_mod.build_scene(sim, ep.scene_id, cfg, semantics=Semantics.for_scene(out / "scenes" / ep.scene_id),
                                      seed=int(cfg.data.seed))
    finally:
        sim.close()
    st = scene.stats
    assert scene.episodes == [] and st["kept"] == 0
    assert st["rejected"]["refined_instruction"] >= 1 and st["refined_instruction_check_failures"]["motion"] >= 1

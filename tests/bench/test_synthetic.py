"""The synthetic benchmark: layout, splits, determinism, resume, and that its episodes are walkable."""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from panovln_cli.bench.format import read_episodes
from panovln_cli.bench.manifest import SPLITS, config_hash, is_current
from panovln_cli.bench.synthetic import build_synthetic_benchmark, ensure_synthetic_benchmark
from panovln_cli.bench.synthetic_instructions import (
    INSTRUCTION_TOKEN_LEN,
    build_vocab,
    describe_path,
    encode,
    route_events,
    tokenize,
)
from panovln_cli.config import load_config


def tiny_cfg(tmp: Path | None = None, *extra: str):
    over = ["bench.build_workers=1", *extra]
    if tmp is not None:
        over.append(f"bench.synthetic_dir={tmp}")
    return load_config("smoke/synthetic-bench-tiny", over).config


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    cfg = tiny_cfg(out)
    man = build_synthetic_benchmark(cfg, out)
    return cfg, out, man


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_layout_splits_and_episode_contents(built):
    cfg, out, man = built
    assert (out / "manifest.json").exists()
    assert man["config_hash"] == config_hash(cfg) and man["seed"] == cfg.bench.seed
    eps = {s: read_episodes(out / "episodes" / s / f"{s}.json.gz", scenes_dir=out / "scenes") for s in SPLITS}
    b = cfg.bench
    assert len(eps["train"]) == b.houses_train * b.episodes_per_house
    assert len(eps["val_seen"]) == b.houses_train * b.val_seen_per_house
    assert len(eps["val_unseen"]) == b.houses_val_unseen * b.episodes_per_house
    assert b.houses_val_dev >= 1 and len(eps["val_dev"]) == b.houses_val_dev * b.episodes_per_house
    scenes = {s: {e.scene_id for e in v} for s, v in eps.items()}
    assert scenes["val_seen"] <= scenes["train"] and not (scenes["val_unseen"] & scenes["train"])
    # val_dev (selection) houses are neither training nor val_unseen (report) houses
    assert not scenes["val_dev"] & (scenes["train"] | scenes["val_unseen"])
    assert man["houses"]["val_dev"] and not set(man["houses"]["val_dev"]) & set(man["houses"]["val_unseen"])
    assert all(s.startswith("synthetic/house_") for v in scenes.values() for s in v)
    ids = [e.episode_id for v in eps.values() for e in v]
    assert len(ids) == len(set(ids))
    pairs = [(tuple(e.start_position), tuple(e.goal_position)) for e in eps["train"] + eps["val_seen"]]
    assert len(pairs) == len(set(pairs))  # val_seen episodes differ from train ones
    raw = json.loads(gzip.decompress((out / "episodes/train/train.json.gz").read_bytes()))
    assert isinstance(raw["episodes"][0]["episode_id"], int) and raw["instruction_vocab"]["PAD_INDEX"] == 0
    for e in [x for v in eps.values() for x in v]:
        assert b.min_geodesic_m <= e.geodesic_distance <= b.max_geodesic_m
        assert e.goals[0].radius == cfg.eval.success_distance_m
        assert e.gt_actions[-1] == 0 and len(e.gt_locations) == len(e.gt_actions) + 1
        assert len(e.reference_path) >= 2 and np.allclose(e.reference_path[0], e.start_position)
        assert len(e.instruction_text.split()) >= 4 and len(e.instruction_tokens) == INSTRUCTION_TOKEN_LEN
        assert abs(np.linalg.norm(e.start_rotation) - 1) < 1e-9


def test_gt_actions_replayed_in_a_fresh_simulator_reach_the_goal(built):
    from panovln_cli.sim.mesh import MeshSimulator

    cfg, out, _ = built
    sim = MeshSimulator(cfg.sim, scenes_dir=str(out / "scenes"))
    try:
        for split in SPLITS:
            for e in read_episodes(out / "episodes" / split / f"{split}.json.gz"):
                sim.load_scene(e.scene_id)
                sim.reset(e.start_position, e.start_rotation)
                for a in e.gt_actions:
                    st = sim.step(a).state
                assert np.allclose(st.position, e.gt_locations[-1], atol=1e-6)
                assert sim.geodesic_distance(st.position, e.goal_position) <= cfg.eval.success_distance_m
    finally:
        sim.close()


def test_shortest_path_gt_reproduces_the_stored_ground_truth(built):
    from panovln_cli.bench.gt import shortest_path_gt
    from panovln_cli.sim.mesh import MeshSimulator

    cfg, out, _ = built
    sim = MeshSimulator(cfg.sim, scenes_dir=str(out / "scenes"))
    try:
        for e in read_episodes(out / "episodes/val_unseen/val_unseen.json.gz")[:2]:
            actions, locations = shortest_path_gt(sim, e, max_steps=cfg.eval.max_steps)
            assert actions == e.gt_actions
            np.testing.assert_allclose(np.array(locations), np.array(e.gt_locations), atol=1e-9)
    finally:
        sim.close()


def test_byte_identical_for_a_seed_whatever_the_workers(built, tmp_path):
    cfg, out, _ = built
    other = tiny_cfg(tmp_path, "bench.build_workers=2")
    man = build_synthetic_benchmark(other, tmp_path)
    assert man["build"]["workers"] == 2
    assert _files(out) == _files(tmp_path)


def test_resume_reuses_and_config_change_is_stale(built, tmp_path):
    cfg, out, _ = built
    again = build_synthetic_benchmark(cfg, out)
    assert again["build"]["houses_built"] == 0 and again["build"]["episodes_built"] == 0
    assert is_current(cfg, out)
    assert not is_current(tiny_cfg(out, "bench.seed=5"), out)
    assert not is_current(cfg, tmp_path / "missing")


def test_ensure_builds_once(tmp_path):
    cfg = tiny_cfg(tmp_path / "syn", "bench.episodes_per_house=1", "bench.val_seen_per_house=1")
    path = ensure_synthetic_benchmark(cfg)
    assert path == tmp_path / "syn" and is_current(cfg)
    m1 = (path / "manifest.json").stat().st_mtime_ns
    ensure_synthetic_benchmark(cfg)
    assert (path / "manifest.json").stat().st_mtime_ns == m1


# ---------------------------------------------------------------- instructions on a hand-made plan
SIDECAR = {
    "rooms": [{"id": 0, "type": "bedroom", "polygon": [[0, 0], [0, 4], [4, 4], [4, 0]]},
              {"id": 1, "type": "hallway", "polygon": [[4, 0], [4, 4], [5.5, 4], [5.5, 0]]},
              {"id": 2, "type": "kitchen", "polygon": [[4, -4], [4, 0], [8, 0], [8, -4]]}],
    "doors": [{"id": 0, "rooms": [0, 1], "position": [4.0, 0, 2.0], "width": 1.0, "kind": "door"},
              {"id": 1, "rooms": [1, 2], "position": [4.75, 0, 0.0], "width": 1.0, "kind": "door"}],
    "objects": [{"id": 0, "label": "fridge", "colour": "red", "room": 2, "position": [5.5, 0.9, -3.2],
                 "size": [0.7, 1.8, 0.7], "yaw": 0.0}],
}


def _route():
    # east through the bedroom door, then a right turn (north = -Z) into the kitchen
    corners = [np.array([1.0, 0, 2.0]), np.array([4.75, 0, 2.0]), np.array([5.3, 0, -2.3])]
    locs = []
    for a, b in zip(corners[:-1], corners[1:]):
        n = int(np.ceil(np.linalg.norm(b - a) / 0.25))
        locs += [a + (b - a) * t for t in np.linspace(0, 1, n, endpoint=False)]
    return locs + [corners[-1]], corners


def test_route_events_and_wording():
    locs, corners = _route()
    heading_east = -math.pi / 2  # heading 0 = -Z, positive left: facing +X is -90°
    ev = route_events(SIDECAR, locs, corners, heading_east)
    assert ev["start_room"] == "bedroom" and ev["goal_room"] == "kitchen"
    assert ev["room_ids"] == [0, 1, 2]
    turns = [p for _i, _k, kind, p in ev["events"] if kind == "turn"]
    assert len(turns) == 1 and turns[0] > 0  # facing +X, turning to -Z is a left turn
    assert ev["goal_object"]["label"] == "fridge"
    texts = {describe_path(SIDECAR, locs, corners, heading_east, np.random.default_rng(s)) for s in range(12)}
    assert len(texts) > 3  # varied wording
    for t in texts:
        assert "kitchen" in t and "red fridge" in t and "left" in t.lower() and "right" not in t.lower()
        assert t[0].isupper() and t.endswith(".")
    a = describe_path(SIDECAR, locs, corners, heading_east, np.random.default_rng(3))
    assert a == describe_path(SIDECAR, locs, corners, heading_east, np.random.default_rng(3))
    # facing the other way first: the instruction starts by turning around
    t = describe_path(SIDECAR, locs, corners, math.pi / 2, np.random.default_rng(0))
    assert any(w in t.lower() for w in ("turn around", "turn back", "u-turn"))


def test_tokens_and_vocab():
    assert tokenize("Walk past the red sofa, then make a U-turn.") == \
        ["walk", "past", "the", "red", "sofa", "then", "make", "a", "u-turn", "."]
    vocab = build_vocab(["go left.", "go right"])
    assert vocab["itos"][:2] == ["<pad>", "<unk>"] and vocab["num_vocab"] == 6
    ids = encode("go up left", vocab, length=6)
    assert ids == [vocab["stoi"]["go"], 1, vocab["stoi"]["left"], 0, 0, 0]


@pytest.mark.slow
def test_oracle_reaches_the_goal_on_default_val_unseen(tmp_path):
    """Acceptance: the shortest-path follower walking every default val_unseen episode stops within
    3 m (geodesic) of the goal in >= 98% of episodes."""
    from panovln_cli.bench.gt import shortest_path_gt
    from panovln_cli.sim.mesh import MeshSimulator

    cfg = load_config(None, [f"bench.synthetic_dir={tmp_path}"]).config
    out = ensure_synthetic_benchmark(cfg)
    eps = read_episodes(out / "episodes/val_unseen/val_unseen.json.gz", scenes_dir=out / "scenes")
    sim = MeshSimulator(cfg.sim, scenes_dir=str(out / "scenes"))
    ok = 0
    try:
        for e in eps:
            _actions, locations = shortest_path_gt(sim, e, max_steps=cfg.eval.max_steps)
            ok += sim.geodesic_distance(locations[-1], e.goal_position) <= cfg.eval.success_distance_m
    finally:
        sim.close()
    rate = ok / len(eps)
    print(f"oracle success on synthetic val_unseen: {ok}/{len(eps)} = {rate:.3f}")
    assert len(eps) == cfg.bench.houses_val_unseen * cfg.bench.episodes_per_house
    assert rate >= 0.98


def test_val_dev_ids_follow_val_unseen_so_val_unseen_ids_do_not_move(built):
    cfg, out, _ = built
    ids = {s: [int(e.episode_id) for e in read_episodes(out / "episodes" / s / f"{s}.json.gz")] for s in SPLITS}
    b = cfg.bench
    n_before = b.houses_train * (b.episodes_per_house + b.val_seen_per_house)
    assert min(ids["val_unseen"]) == n_before + 1 and min(ids["val_dev"]) == max(ids["val_unseen"]) + 1


def test_eval_step_budget_does_not_change_the_benchmark():
    """eval.max_steps is a budget of the evaluation: an eval preset with a shorter budget
    (smoke/eval-ablation: 120) must reuse the default benchmark, not rebuild it without long episodes."""

    default = load_config("base/cpu").config
    assert config_hash(load_config("base/cpu", ["eval.max_steps=120"]).config) == config_hash(default)
    assert config_hash(load_config("smoke/eval-ablation").config) == config_hash(default)

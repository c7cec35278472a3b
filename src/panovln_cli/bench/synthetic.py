"""The synthetic benchmark: procedural houses + R2R-style episodes in the VLN-CE format (DESIGN §4.1).

:func:`build_synthetic_benchmark` writes, under ``out_dir`` (default ``bench.synthetic_dir``)::

    scenes/synthetic/house_000.glb + house_000.json      houses (sim/procgen.py; sidecar schema there)
    episodes/{split}/{split}.json.gz + {split}_gt.json.gz  splits train, val_seen, val_unseen, val_dev
    manifest.json                                        seed, config hash, houses, counts
    .cache/house_000.episodes.json                       per-house episodes (resume)

Houses ``0 .. houses_train-1`` give the ``train`` and ``val_seen`` splits (different episodes of the
same houses); the next ``houses_val_unseen`` houses give ``val_unseen``, and ``houses_val_dev`` more
houses, drawn from a third seed stream, give ``val_dev``: unseen houses to select checkpoints and
settings on, so ``val_unseen`` stays a split nobody selects on. Each episode: a start and
a goal sampled on the walkable area of the embedded ``mesh`` simulator, geodesic distance in
``[min_geodesic_m, max_geodesic_m]``, a random start heading, the shortest path's corners as
``reference_path``, the shortest-path follower's ``actions``/``locations`` as ground truth and a
template instruction from the house semantics (``synthetic_instructions.py``). Pairs whose
follower rollout does not reach the goal are discarded (counted in the manifest). ``scene_id``
is relative to ``OUT/scenes``. Everything derives from ``bench.seed``: the same config gives
byte-identical files. Houses and per-house episodes already written with the same hash are
reused, so an interrupted build resumes where it stopped.
"""

from __future__ import annotations

import json
import logging
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..config.sections.eval import MAX_EPISODE_STEPS  # the episodes' step bound, not eval.max_steps
from ..errors import DataError
from .manifest import (
    MANIFEST,
    POOL_VAL_DEV,
    SCENE_SUBDIR,
    SPLITS,
    SYNTHETIC_VERSION,
    _digest,
    config_hash,
    episode_params,
    house_params,
    synthetic_status,
)

log = logging.getLogger(__name__)

FEASIBLE_M = 0.5  # the follower's rollout must end this close (geodesic) to the goal
STARTS_PER_GOAL = 16
ATTEMPTS_PER_EPISODE = 40

Progress = Callable[[int, int, str], None]


def _plan(cfg: Any) -> list[dict[str, Any]]:
    b = cfg.bench
    n_val = b.val_unseen_per_house or b.episodes_per_house
    plan = []
    for i in range(b.houses_train):
        plan.append({"name": f"house_{i:03d}", "index": i, "held_out": False,
                     "counts": {"train": b.episodes_per_house, "val_seen": b.val_seen_per_house}})
    for j in range(b.houses_val_unseen):
        plan.append({"name": f"house_{b.houses_train + j:03d}", "index": j, "held_out": True,
                     "counts": {"val_unseen": n_val}})
    for j in range(b.houses_val_dev):
        plan.append({"name": f"house_{b.houses_train + b.houses_val_unseen + j:03d}", "index": j,
                     "held_out": POOL_VAL_DEV, "counts": {"val_dev": n_val}})
    return plan


# ---------------------------------------------------------------- one house
def _ensure_house(cfg: Any, item: dict, scenes: Path) -> tuple[dict, bool]:
    from ..sim.procgen import generate_house, write_house

    params = house_params(cfg, item["index"], item["held_out"])
    h = _digest(params)
    side_path = scenes / f"{item['name']}.json"
    glb_path = scenes / f"{item['name']}.glb"
    if side_path.exists() and glb_path.exists():
        try:
            side = json.loads(side_path.read_text())
            if side.get("house_hash") == h:
                return side, False
        except (OSError, json.JSONDecodeError):
            pass
    house = generate_house(params["seed"], params["min_area_m2"], params["max_area_m2"],
                           ceiling=params["ceiling"], furniture=params["furniture"])
    write_house(house, scenes, item["name"], extra={"house_hash": h})
    return json.loads(side_path.read_text()), True


def _sample_house_episodes(cfg: Any, sim: Any, sidecar: dict, n: int, rng: np.random.Generator) -> tuple[list, int]:
    from ..erp import heading_to_quat
    from ..sim.base import AgentState
    from ..sim.follower import shortest_path_actions
    from .synthetic_instructions import describe_path, room_at, route_events

    b = cfg.bench
    out: list[dict] = []
    rejected = 0
    attempts = 0
    while len(out) < n and attempts < n * ATTEMPTS_PER_EPISODE:
        attempts += 1
        goal = np.asarray(sim.sample_navigable_point(rng), dtype=np.float64)
        cross = rng.random() < b.cross_room_fraction
        goal_room = room_at(sidecar, goal)
        start = None
        for _ in range(STARTS_PER_GOAL):
            cand = np.asarray(sim.sample_navigable_point(rng), dtype=np.float64)
            if cross and room_at(sidecar, cand) == goal_room:
                continue
            d = sim.geodesic_distance(cand, goal)
            if not (b.min_geodesic_m <= d <= b.max_geodesic_m):
                continue
            if any(np.linalg.norm(cand - e["_start"]) < 1.0 and np.linalg.norm(goal - e["_goal"]) < 1.0 for e in out):
                continue
            start, geo = cand, float(d)
            break
        if start is None:
            continue
        heading = float(rng.uniform(-math.pi, math.pi))
        actions, locations = shortest_path_actions(sim, AgentState.from_heading(start, heading), goal,
                                                   max_steps=MAX_EPISODE_STEPS)
        if not (sim.geodesic_distance(locations[-1], goal) <= FEASIBLE_M):
            rejected += 1
            continue
        corners = [np.asarray(p, dtype=np.float64) for p in sim.shortest_path(start, goal)]
        if len(corners) < 2:
            rejected += 1
            continue
        text = describe_path(sidecar, locations, corners, heading, rng)
        ev = route_events(sidecar, locations, corners, heading)
        out.append({"_start": start, "_goal": goal, "start_position": start.tolist(),
                    "start_rotation": heading_to_quat(heading).tolist(), "goal": goal.tolist(),
                    "geodesic_distance": geo, "reference_path": [c.tolist() for c in corners],
                    "instruction_text": text, "rooms": ev["room_ids"],
                    "actions": [int(a) for a in actions],
                    "locations": [np.asarray(p, dtype=np.float64).tolist() for p in locations]})
    for e in out:
        e.pop("_start")
        e.pop("_goal")
    return out, rejected


def _episodes_key(cfg: Any, item: dict, sidecar: dict) -> str:
    return _digest({"house": sidecar.get("house_hash"), "episodes": episode_params(cfg), "counts": item["counts"]})


def _cached_episodes(cfg: Any, item: dict, sidecar: dict, cache: Path) -> dict | None:
    cpath = cache / f"{item['name']}.episodes.json"
    try:
        doc = json.loads(cpath.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return doc if doc.get("key") == _episodes_key(cfg, item, sidecar) else None


def _house_episodes(cfg: Any, item: dict, sidecar: dict, sim: Any, cache: Path) -> dict:
    from ..fileio import atomic_write_json

    sim.load_scene(f"{SCENE_SUBDIR}/{item['name']}.glb")
    rng = np.random.default_rng([int(cfg.bench.seed), int(item["held_out"]), int(item["index"]), 7])
    total = sum(item["counts"].values())
    eps, rejected = _sample_house_episodes(cfg, sim, sidecar, total, rng)
    splits: dict[str, list] = {}
    k = 0
    for split, n in item["counts"].items():
        splits[split] = eps[k:k + n]
        k += n
    doc = {"key": _episodes_key(cfg, item, sidecar), "house": item["name"], "splits": splits, "rejected": rejected}
    atomic_write_json(cache / f"{item['name']}.episodes.json", doc, indent=None)
    return doc


def build_house(cfg: Any, item: dict, out: str | Path) -> tuple[dict, dict]:
    """One house of the plan: write (or reuse) its scene and its episodes; worker entry point."""
    from ..sim.base import make_simulator

    out = Path(out)
    side, new = _ensure_house(cfg, item, out / "scenes" / SCENE_SUBDIR)
    doc = _cached_episodes(cfg, item, side, out / ".cache")
    fresh = doc is None
    if doc is None:
        sim = make_simulator(cfg.sim.model_copy(update={"backend": "mesh"}), scenes_dir=str(out / "scenes"))
        try:
            doc = _house_episodes(cfg, item, side, sim, out / ".cache")
        finally:
            sim.close()
    info = {"name": item["name"], "area_m2": side["area_m2"], "rooms": len(side["rooms"]),
            "objects": len(side["objects"]), "house_built": new, "episodes_built": fresh}
    return info, doc


def _workers(cfg: Any, n_items: int) -> int:
    import os

    w = cfg.bench.build_workers
    if w is None:
        try:
            cores = len(os.sched_getaffinity(0))
        except AttributeError:  # pragma: no cover
            cores = os.cpu_count() or 1
        w = min(2, cores)
    return max(1, min(int(w), n_items))


# ---------------------------------------------------------------- the benchmark
def build_synthetic_benchmark(cfg: Any, out_dir: str | Path | None = None,
                              progress: Progress | None = None) -> dict[str, Any]:
    """Build (or resume) the synthetic benchmark under ``out_dir``; returns the manifest
    (plus a ``build`` entry with timings and reuse counts that is not written to disk)."""
    from ..fileio import atomic_write_json
    from .format import Episode, Goal, save_episodes
    from .synthetic_instructions import build_vocab, encode

    t0 = time.perf_counter()
    out = Path(out_dir if out_dir is not None else cfg.bench.synthetic_dir)
    plan = _plan(cfg)
    results: dict[str, tuple[dict, dict]] = {}

    def done(info: dict, doc: dict, item: dict) -> None:
        results[item["name"]] = (info, doc)
        if progress is not None:
            kind = "+".join(item["counts"]) if item["held_out"] else "train+val_seen"
            n_eps = sum(len(v) for v in doc["splits"].values())
            progress(len(results), len(plan), f"{item['name']} ({kind}, {info['area_m2']:.0f} m², "
                                              f"{info['rooms']} rooms): {n_eps} episodes")

    workers = _workers(cfg, len(plan))
    if workers == 1:
        for item in plan:
            done(*build_house(cfg, item, out), item)
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        from ..parent_watch import exit_with_parent

        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=exit_with_parent,
                                 initargs=(os.getpid(),)) as pool:
            futs = {pool.submit(build_house, cfg, item, str(out)): item for item in plan}
            for fut in as_completed(futs):
                done(*fut.result(), futs[fut])
    records: dict[str, list[tuple[str, dict]]] = {s: [] for s in SPLITS}
    built = sum(int(results[p["name"]][0]["house_built"]) for p in plan)
    reused = len(plan) - built
    rejected = 0
    for item in plan:
        _info, doc = results[item["name"]]
        rejected += int(doc.get("rejected", 0))
        for split, eps in doc["splits"].items():
            records[split].extend((item["name"], e) for e in eps)
    vocab = build_vocab([e["instruction_text"] for s in SPLITS for _h, e in records[s]])
    radius = float(cfg.eval.success_distance_m)
    next_id = 1
    counts: dict[str, dict[str, Any]] = {}
    for split in SPLITS:
        episodes = []
        for house, e in records[split]:
            episodes.append(Episode(
                episode_id=str(next_id), trajectory_id=next_id, scene_id=f"{SCENE_SUBDIR}/{house}.glb",
                start_position=np.asarray(e["start_position"]), start_rotation=np.asarray(e["start_rotation"]),
                goals=[Goal(np.asarray(e["goal"]), radius)], instruction_text=e["instruction_text"],
                reference_path=[np.asarray(p) for p in e["reference_path"]],
                geodesic_distance=e["geodesic_distance"], instruction_tokens=encode(e["instruction_text"], vocab),
                gt_actions=e["actions"], gt_locations=[np.asarray(p) for p in e["locations"]],
                extra={"info": {"house": house, "rooms": e["rooms"]}}))
            next_id += 1
        save_episodes(out / "episodes" / split / f"{split}.json.gz", episodes, instruction_vocab=vocab)
        geo = [ep.geodesic_distance for ep in episodes]
        counts[split] = {"episodes": len(episodes), "houses": len({h for h, _ in records[split]}),
                         "mean_geodesic_m": round(float(np.mean(geo)), 3) if geo else None,
                         "mean_gt_actions": round(float(np.mean([len(ep.gt_actions) for ep in episodes])), 2)
                         if episodes else None}
    manifest = {
        "version": SYNTHETIC_VERSION, "seed": int(cfg.bench.seed), "config_hash": config_hash(cfg),
        "scenes_dir": "scenes", "scene_prefix": SCENE_SUBDIR,
        "houses": {"train": [p["name"] for p in plan if not p["held_out"]],
                   "val_unseen": [p["name"] for p in plan if "val_unseen" in p["counts"]],
                   "val_dev": [p["name"] for p in plan if "val_dev" in p["counts"]]},
        "splits": counts, "rejected_pairs": rejected, "vocab_size": vocab["num_vocab"],
        "params": {"house": {k: v for k, v in house_params(cfg, 0, False).items() if k != "seed"},
                   "episodes": episode_params(cfg)},
    }
    atomic_write_json(out / MANIFEST, manifest)
    result = dict(manifest)
    result["build"] = {"seconds": round(time.perf_counter() - t0, 2), "houses_built": built,
                       "houses_reused": reused, "workers": workers,
                       "episodes_built": sum(int(results[p["name"]][0]["episodes_built"]) for p in plan),
                       "out_dir": str(out)}
    return result


def ensure_synthetic_benchmark(cfg: Any, progress: Progress | None = None, out_dir: str | Path | None = None, *,
                               where: str | None = None) -> Path:
    """The benchmark directory (``out_dir``, default ``bench.synthetic_dir``) for ``cfg``, built when
    needed under the one rebuild rule that ``panovln eval``, ``train``, ``serve-robot`` and geometry
    pre-training all follow (through :func:`~.load.load_episodes` or directly):

    * missing (never built, or a build that stopped before its manifest): built; finished houses and
      per-house episodes are reused, so an interrupted build resumes;
    * this config's manifest with files missing: completed the same way;
    * written by an older generator version (``SYNTHETIC_VERSION``): stale, rebuilt there;
    * built from **other settings** by this generator version: refused with a :class:`DataError`
      (``where`` names the config keys, default ``bench.* / eval.success_distance_m / sim.*``) —
      rebuilding would replace, in place, the episodes and scenes that earlier runs, their replays
      and running jobs refer to. Only the explicit ``panovln build-data --synthetic-bench`` writes
      over such a directory (with a note);
    * a ``panovln build-data`` dataset (``dataset.json``): refused, never overwritten.

    :meth:`SyntheticStatus.notice` is what a command prints before a build.
    """
    st = synthetic_status(cfg, out_dir)
    err = st.refusal(where)
    if err is not None:
        raise err
    if st.builds:
        log.info("%s", st.notice())
        try:
            build_synthetic_benchmark(cfg, st.out_dir, progress=progress)
        except OSError as exc:
            raise DataError(f"cannot write the synthetic benchmark: {exc}", where=str(st.out_dir),
                            fix="set bench.synthetic_dir to a writable directory") from exc
    return st.out_dir

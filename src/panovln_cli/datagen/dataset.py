"""``panovln build-data`` (decision-centric): many scenes in parallel, resumable, with a stats report.

Layout of the output directory (the VLN-CE format of DESIGN §4.1, same layout as the synthetic
benchmark so ``train`` and ``eval`` read it the same way)::

    OUT/scenes/procedural/house_000.glb + .json   procedural houses (unless --scenes-dir)
    OUT/episodes/train/train.json.gz + train_gt.json.gz
    OUT/samples/train.jsonl                       training states (sampling.py: stride-6 grid + turns + stop)
    OUT/stats.json, OUT/turn_angles.png           the report (kept/rejected per check, branching, turns)
    OUT/work/<scene>.json                          per-scene results (resume: finished scenes are skipped)
    OUT/dataset.json                               what was built, from which config
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataError
from ..fileio import atomic_write_json, atomic_write_text, dumps, read_json

PROCEDURAL_SUBDIR = "procedural"
TURN_BINS_DEG = tuple(range(30, 181, 15))  # 30-45, 45-60, ..., 165-180 (appendix figure)
Progress = Callable[[int, int, str], None]


def data_config_hash(cfg: Any) -> str:
    keys = {"data": cfg.data.model_dump(mode="json"), "sim": cfg.sim.model_dump(mode="json"),
            "eval_max_steps": cfg.eval.max_steps}
    keys["data"].pop("workers", None)
    return hashlib.sha256(json.dumps(keys, sort_keys=True).encode()).hexdigest()[:16]


def replaced_config_hash(out_dir: str | Path, cfg: Any) -> str | None:
    """The config hash of the dataset in ``out_dir`` when it was built from another configuration (its
    scenes are rebuilt and replace it), else None (no dataset there, an unreadable one, or this config's)."""
    from ..errors import DataError

    path = Path(out_dir) / "dataset.json"
    if not path.is_file():
        return None
    try:
        old = read_json(path).get("config_hash")
    except (DataError, AttributeError):
        return None
    return old if old and old != data_config_hash(cfg) else None


def plan_scenes(cfg: Any, out: Path) -> list[dict]:
    """The scenes to process: real meshes under ``data.scenes_dir`` or procedural houses to make."""
    d = cfg.data
    if d.scenes_dir:
        from ..errors import DataError
        from ..sim.scene import SCENE_EXTENSIONS

        root = Path(d.scenes_dir)
        files = sorted(p for p in root.rglob("*") if p.suffix.lower() in SCENE_EXTENSIONS)
        if not files:
            raise DataError(f"no scene meshes ({', '.join(SCENE_EXTENSIONS)}) under {root}", where="data.scenes_dir",
                            fix="point --scenes-dir at e.g. data/scene_datasets/hm3d/train")
        return [{"scene_id": f.relative_to(root).as_posix(), "path": str(f), "scenes_root": str(root)}
                for f in files[: d.scenes]]
    return [{"scene_id": f"{PROCEDURAL_SUBDIR}/house_{i:03d}.glb", "house_seed": int(d.seed) * 100003 + i,
             "path": str(out / "scenes" / PROCEDURAL_SUBDIR / f"house_{i:03d}.glb"),
             "scenes_root": str(out / "scenes")} for i in range(d.scenes)]


def _work_file(out: Path, item: dict) -> Path:
    return out / "work" / (item["scene_id"].replace("/", "__") + ".json")


def run_scene(cfg_data: dict, item: dict, out: str) -> dict:
    """One scene, in a worker process: (house generation), routes, checks, instructions."""
    from ..config.schema import PanovlnConfig
    from ..instructions.semantics import Semantics
    from ..sim.base import make_simulator
    from .build import build_scene

    cfg = PanovlnConfig.model_validate(cfg_data)
    outp = Path(out)
    t0 = time.perf_counter()
    path = Path(item["path"])
    if "house_seed" in item and not (path.exists() and path.with_suffix(".json").exists()):
        from ..sim.procgen import generate_house, write_house

        house = generate_house(item["house_seed"], cfg.data.house_min_area_m2, cfg.data.house_max_area_m2)
        write_house(house, path.parent, path.stem)
    sim = make_simulator(cfg.sim, scenes_dir=item["scenes_root"])
    try:
        sim.load_scene(item["scene_id"])
        res = build_scene(sim, item["scene_id"], cfg, semantics=Semantics.for_scene(path), seed=int(cfg.data.seed))
    finally:
        sim.close()
    doc = {"config_hash": data_config_hash(cfg), "scene_id": item["scene_id"], "episodes": res.episodes,
           "samples": res.samples, "stats": res.stats, "seconds": round(time.perf_counter() - t0, 3)}
    atomic_write_json(_work_file(outp, item), doc, indent=None)
    return {"scene_id": item["scene_id"], "kept": len(res.episodes), "seconds": doc["seconds"]}


def _load_done(out: Path, item: dict, chash: str) -> dict | None:
    f = _work_file(out, item)
    if not f.exists():
        return None
    try:
        doc = read_json(f)
    except DataError:  # unreadable: the scene is built again (any other error is a bug and surfaces)
        return None
    return doc if isinstance(doc, dict) and doc.get("config_hash") == chash else None


def build_dataset(cfg: Any, out_dir: str | Path, *, progress: Progress | None = None) -> dict:
    """Build (or resume) the decision-centric dataset; returns the stats report."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    chash = data_config_hash(cfg)
    plan = plan_scenes(cfg, out)
    todo = [it for it in plan if _load_done(out, it, chash) is None]
    done = len(plan) - len(todo)
    t0 = time.perf_counter()
    if progress:
        progress(done, len(plan), f"{done} scene(s) already done")
    cfg_data = cfg.model_dump(mode="json")
    workers = min(int(cfg.data.workers), max(1, len(todo)))
    if workers <= 1:
        for it in todo:
            info = run_scene(cfg_data, it, str(out))
            done += 1
            if progress:
                progress(done, len(plan), f"{info['scene_id']}: {info['kept']} routes in {info['seconds']:.1f}s")
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        from ..parent_watch import exit_with_parent

        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=exit_with_parent,
                                 initargs=(os.getpid(),)) as pool:
            futs = [pool.submit(run_scene, cfg_data, it, str(out)) for it in todo]
            for fut in as_completed(futs):
                info = fut.result()
                done += 1
                if progress:
                    progress(done, len(plan), f"{info['scene_id']}: {info['kept']} routes in {info['seconds']:.1f}s")
    docs = [_load_done(out, it, chash) for it in plan]
    report = merge(cfg, out, docs)
    report["build_seconds"] = round(time.perf_counter() - t0, 2)
    report["workers"] = workers
    atomic_write_json(out / "stats.json", report)
    return report


def merge(cfg: Any, out: Path, docs: list[dict]) -> dict:
    """Write the episode files, samples and the report from the per-scene results (in plan order)."""
    from ..bench.format import read_episodes, save_episodes
    from ..fileio import atomic_write_json as _wj

    eps_json = [e for d in docs for e in d["episodes"]]
    tmp = out / "work" / "_merged.json.gz"
    _wj(tmp, {"episodes": [e["episode"] for e in eps_json]}, indent=None)
    _wj(out / "work" / "_merged_gt.json.gz", {e["episode"]["episode_id"]: e["gt"] for e in eps_json}, indent=None)
    episodes = read_episodes(tmp) if eps_json else []
    save_episodes(out / "episodes" / "train" / "train.json.gz", episodes, int_ids=False)
    lines = [dumps(s) for d in docs for s in d["samples"]]
    atomic_write_text(out / "samples" / "train.jsonl", "\n".join(lines) + ("\n" if lines else ""))
    report = report_from(docs)
    atomic_write_json(out / "dataset.json", {"kind": "decision-centric", "config_hash": data_config_hash(cfg),
                                             "scenes": [d["scene_id"] for d in docs],
                                             "episodes": len(episodes), "samples": len(lines),
                                             "splits": {"train": len(episodes)}})
    write_turn_figure(report["turns"], out / "turn_angles.png")
    return report


def turn_histogram(angles: list[float]) -> dict:
    a = np.asarray([x for x in angles if x >= TURN_BINS_DEG[0]], dtype=np.float64)
    counts, _ = np.histogram(a, bins=np.asarray(TURN_BINS_DEG, dtype=np.float64))
    total = int(counts.sum())
    labels = [f"{lo}-{hi}" for lo, hi in zip(TURN_BINS_DEG, TURN_BINS_DEG[1:])]
    frac = (counts / total).round(4).tolist() if total else [0.0] * len(counts)
    share_45 = float(counts[1:].sum() / total) if total else 0.0
    return {"bins_deg": list(TURN_BINS_DEG), "labels": labels, "counts": counts.tolist(), "fraction": frac,
            "turns_ge_30": total, "share_45_180": round(share_45, 4), "turn_angles_deg": [round(x, 2) for x in a]}


def _per10(bps: list[int], lengths: list[float]) -> float:
    total = float(sum(lengths))
    return round(10.0 * sum(bps) / total, 3) if total > 0 else 0.0


def report_from(docs: list[dict]) -> dict:
    from collections import Counter

    st = [d["stats"] for d in docs]
    rejected: Counter = Counter()
    instr: Counter = Counter()
    refine: Counter = Counter()
    for s in st:
        rejected.update(s.get("rejected", {}))
        instr.update(s.get("instruction_check_failures", {}))
        refine.update(s.get("refined_instruction_check_failures", {}))
    bps = [b for s in st for b in s["branching_points"]]
    lens = [x for s in st for x in s["route_length_m"]]
    bbps = [b for s in st for b in s["baseline_branching_points"]]
    blens = [x for s in st for x in s["baseline_route_length_m"]]
    ours, base = _per10(bps, lens), _per10(bbps, blens)
    agree = [s["area_agreement"] for s in st if "area_agreement" in s]
    return {
        "scenes": len(docs), "candidates": sum(s["candidates"] for s in st), "kept": sum(s["kept"] for s in st),
        "rejected": dict(rejected), "instruction_check_failures": dict(instr),
        "refined_instruction_check_failures": dict(refine),
        "samples": sum(s["samples"] for s in st),
        "branching_points_per_route": round(float(np.mean(bps)), 3) if bps else 0.0,
        "branching_per_10m": ours, "baseline_branching_per_10m": base,
        "branching_ratio_vs_random": round(ours / base, 3) if base > 0 else None,
        "mean_route_length_m": round(float(np.mean(lens)), 3) if lens else 0.0,
        "area_agreement": {k: round(float(np.mean([a[k] for a in agree])), 4) for k in ("purity", "coverage", "ari")}
        if agree else None,
        "turns": turn_histogram([t for s in st for t in s["turn_angles_deg"]]),
        "per_scene": [{k: s[k] for k in ("scene_id", "areas", "branching_places", "candidates", "kept")} for s in st],
    }


def write_turn_figure(turns: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=120)
    ax.bar(range(len(turns["labels"])), [100 * f for f in turns["fraction"]], color="#3b7dd8")
    ax.set_xticks(range(len(turns["labels"])), turns["labels"], rotation=45, ha="right")
    ax.set_xlabel("turn angle (degrees)")
    ax.set_ylabel("share of turns ≥ 30° (%)")
    ax.set_title(f"Route turns: {turns['turns_ge_30']} turns ≥ 30°, 45–180°: {100 * turns['share_45_180']:.1f}%")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)

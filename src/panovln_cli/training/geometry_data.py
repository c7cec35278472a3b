"""Rendered RGB + range ERP pairs for :mod:`.geometry_pretrain` (the one reader/writer of ``OUT/data/*.npz``).

Pairs are rendered by the simulator at random navigable positions and headings (seeded per house and
split), at ``height`` and resized to the encoder input ``size`` (W, H) as the policy resizes its current
ERP: RGB with cv2 INTER_AREA, range with :func:`~panovln_cli.policy.geometry.depth_input` (clamped to
``DEPTH_MAX_M``). Range is stored as float16 (also in memory, so a rerun reads the same values).
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataError
from ..fileio import atomic_write_bytes

log = logging.getLogger(__name__)
Progress = Callable[[int, int, str], None]

DATA_VERSION = 1  # bump when the rendering or the stored arrays change (invalidates data/*.npz)
POOLS = {"train": 0, "val_dev": 1}  # seed streams of the rendered positions


def digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


@dataclass
class DepthPairs:
    """Rendered pairs at the encoder input size."""

    rgb: np.ndarray  # (N, h, w, 3) uint8
    depth: np.ndarray  # (N, h, w) float32 range in metres, in [0, DEPTH_MAX_M]
    house: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=str))  # (N,)
    pose: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (N, 4): x, y, z, heading

    def __len__(self) -> int:
        return len(self.rgb)


def benchmark_houses(cfg: Any, split: str, bench: Any = None, progress: Progress | None = None):
    """(scenes dir, [(house, scene id)], manifest hash) of ``split``'s houses of a synthetic benchmark
    (``bench`` or ``cfg.bench``), under the one rebuild rule (``bench.synthetic.ensure_synthetic_benchmark``):
    built first when missing, never rebuilt over other settings."""
    from ..bench.manifest import read_manifest
    from ..bench.synthetic import ensure_synthetic_benchmark

    c = cfg if bench is None else cfg.model_copy(update={"bench": bench})
    where = "bench.*" if bench is None else "geometry_pretrain.val_bench.*"
    cb = (lambda d, t, m: progress(d, t, f"benchmark: {m}")) if progress else None
    root = Path(ensure_synthetic_benchmark(c, progress=cb, where=where))
    man = read_manifest(root) or {}
    houses = list(man.get("houses", {}).get(split, []))
    if not houses:
        raise DataError(f"the synthetic benchmark in {root} has no {split} houses", where=where,
                        fix="give geometry_pretrain.val_bench a benchmark with val_dev houses, e.g. "
                            "--set geometry_pretrain.val_bench.synthetic_dir=data/synthetic")
    prefix = man.get("scene_prefix", "synthetic")
    return root / man.get("scenes_dir", "scenes"), [(h, f"{prefix}/{h}.glb") for h in houses], man["config_hash"]


def render_pairs(sim_cfg: Any, scenes_dir: str | Path, scenes: list[tuple[str, str]], per_house: int, *,
                 size: tuple[int, int], height: int, seed: int, pool: int = 0,
                 progress: Progress | None = None) -> DepthPairs:
    """``per_house`` pairs per (house, scene id), at random navigable points and headings (seeded per house)."""
    import cv2

    from ..policy.geometry import depth_input
    from ..sim.base import AgentState, make_simulator

    w, h = int(size[0]), int(size[1])
    rgb, depth, house, pose = [], [], [], []
    sim = make_simulator(sim_cfg, scenes_dir=str(scenes_dir))
    try:
        for i, (name, scene_id) in enumerate(scenes):
            sim.load_scene(scene_id)
            rng = np.random.default_rng([int(seed), int(pool), i])
            for _ in range(per_house):
                p = np.asarray(sim.sample_navigable_point(rng), dtype=np.float64)
                heading = float(rng.uniform(-math.pi, math.pi))
                obs = sim.render_erp(height, depth=True, state=AgentState.from_heading(p, heading))
                img = obs.rgb if obs.rgb.shape[:2] == (h, w) else cv2.resize(obs.rgb, (w, h),
                                                                             interpolation=cv2.INTER_AREA)
                rgb.append(img)
                depth.append(depth_input(obs.depth, (w, h)).astype(np.float16))  # what the cache stores
                house.append(name)
                pose.append([*p, heading])
            if progress:
                progress(i + 1, len(scenes), f"render: {name} ({per_house} panoramas)")
    finally:
        sim.close()
    return DepthPairs(np.stack(rgb), np.stack(depth).astype(np.float32), np.asarray(house, dtype=str),
                      np.asarray(pose, dtype=np.float64))


def cached_pairs(path: Path, key: str, make: Callable[[], DepthPairs]) -> DepthPairs:
    """The pairs stored at ``path`` under ``key``, else ``make()`` written there (one compressed .npz)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) == key:
                return DepthPairs(z["rgb"], z["depth"].astype(np.float32), z["house"], z["pose"])
            log.info("%s was rendered from other settings: rendering again", path)
    except (OSError, ValueError, KeyError):
        pass
    pairs = make()
    buf = io.BytesIO()
    np.savez_compressed(buf, key=np.asarray(key), rgb=pairs.rgb, depth=pairs.depth.astype(np.float16),
                        house=pairs.house, pose=pairs.pose)
    atomic_write_bytes(path, buf.getvalue())
    return pairs


def split_pairs(cfg: Any, out: Path, split: str, bench: Any, n_houses: int | None, per_house: int,
                size: tuple[int, int], height: int, progress: Progress | None) -> tuple[DepthPairs, str]:
    """The rendered pairs of one split (cached in ``out/data/<split>.npz``) and their key."""
    gp = cfg.geometry_pretrain
    scenes_dir, scenes, bench_hash = benchmark_houses(cfg, split, bench, progress)
    scenes = scenes[:n_houses] if n_houses else scenes
    key = digest({"version": DATA_VERSION, "bench": bench_hash, "scenes": scenes, "per_house": per_house,
                  "size": size, "height": height, "seed": gp.seed, "pool": POOLS[split],
                  "sim": cfg.sim.model_dump(mode="json")})

    def make() -> DepthPairs:
        return render_pairs(cfg.sim, scenes_dir, scenes, per_house, size=size, height=height, seed=gp.seed,
                            pool=POOLS[split], progress=progress)

    return cached_pairs(out / "data" / f"{split}.npz", key, make), key

"""What a synthetic benchmark directory holds, and whether it is the one a config asks for.

The manifest (``OUT/manifest.json``, written last by :func:`~.synthetic.build_synthetic_benchmark`)
records the generator version and a hash of every setting the files depend on (:func:`config_hash`:
the houses, the episode rules, ``eval.success_distance_m`` and the ``sim`` motion keys, the split
counts). :func:`synthetic_status` compares a directory with a config; the rebuild rule that acts on
it is :func:`~.synthetic.ensure_synthetic_benchmark`'s.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..config.sections.eval import MAX_EPISODE_STEPS  # the episodes' step bound, not eval.max_steps
from ..errors import DataError

SYNTHETIC_VERSION = 4  # bump when sampling, the expert or instruction wording changes (invalidates caches)
# 4: the shortest-path follower no longer dithers (F-L-F-R-…) between two grid headings
MANIFEST = "manifest.json"
SCENE_SUBDIR = "synthetic"
SPLITS = ("train", "val_seen", "val_unseen", "val_dev")  # the order of episode ids: val_dev last keeps the
# ids of val_unseen what they were before val_dev existed
# house pools: each draws its houses' seeds from its own stream (SeedSequence([bench.seed, pool, index]))
POOL_TRAIN, POOL_VAL_UNSEEN, POOL_VAL_DEV = 0, 1, 2


# ---------------------------------------------------------------- hashes
def _digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def house_params(cfg: Any, index: int, held_out: bool | int) -> dict[str, Any]:
    """Everything a house depends on (its seed derives from ``bench.seed`` and its slot).

    ``held_out`` is the house pool: False/0 train, True/1 val_unseen, 2 val_dev."""
    from ..sim.procgen import GENERATOR

    b = cfg.bench
    seed = int(np.random.SeedSequence([int(b.seed), int(held_out), int(index)]).generate_state(1)[0])
    return {"generator": GENERATOR, "seed": seed, "min_area_m2": b.min_house_area_m2,
            "max_area_m2": b.max_house_area_m2, "furniture": b.furniture, "ceiling": b.ceilings}


def episode_params(cfg: Any) -> dict[str, Any]:
    """Everything the episodes of a house depend on, besides the house itself."""
    b, s = cfg.bench, cfg.sim
    return {"version": SYNTHETIC_VERSION, "seed": b.seed, "min_geodesic_m": b.min_geodesic_m,
            "max_geodesic_m": b.max_geodesic_m, "cross_room_fraction": b.cross_room_fraction,
            "goal_radius_m": cfg.eval.success_distance_m, "max_steps": MAX_EPISODE_STEPS,
            "sim": {k: getattr(s, k) for k in ("grid_cell_m", "agent_radius_m", "agent_height_m",
                                              "max_step_height_m", "forward_step_m", "turn_angle_deg",
                                              "allow_sliding") if hasattr(s, k)}}


def config_hash(cfg: Any) -> str:
    b = cfg.bench
    counts = {k: getattr(b, k) for k in ("houses_train", "houses_val_unseen", "episodes_per_house",
                                         "val_seen_per_house", "val_unseen_per_house")}
    if b.houses_val_dev:  # benchmarks without val_dev keep their old hash
        counts["houses_val_dev"] = b.houses_val_dev
        counts["episode_ids"] = "val_dev last"
    return _digest({"house": house_params(cfg, 0, False), "episodes": episode_params(cfg), "counts": counts})


def read_manifest(out_dir: str | Path) -> dict[str, Any] | None:
    p = Path(out_dir) / MANIFEST
    try:
        return json.loads(p.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def is_current(cfg: Any, out_dir: str | Path | None = None) -> bool:
    """Whether ``out_dir`` holds a complete benchmark built from this config."""
    out = Path(out_dir if out_dir is not None else cfg.bench.synthetic_dir)
    man = read_manifest(out)
    if not man or man.get("config_hash") != config_hash(cfg):
        return False
    for split in SPLITS:
        if not (out / "episodes" / split / f"{split}.json.gz").exists():
            return False
    names = [*man["houses"]["train"], *man["houses"]["val_unseen"], *man["houses"].get("val_dev", [])]
    return all((out / "scenes" / SCENE_SUBDIR / f"{n}.glb").exists() for n in names)


# ---------------------------------------------------------------- status of a directory
BUILD_DATASET_FILE = "dataset.json"  # a 'panovln build-data' dataset, never overwritten by a build
OTHER_SETTINGS_WHERE = "bench.* / eval.success_distance_m / sim.*"


@dataclass(frozen=True)
class SyntheticStatus:
    """A synthetic benchmark directory against a config.

    ``state`` is one of ``current`` (complete and built from this config), ``missing`` (no
    manifest: never built, or a build that stopped before the end), ``incomplete`` (this config's
    manifest, files missing), ``stale`` (written by another generator version), ``other`` (this
    generator version, other settings) or ``dataset`` (a ``panovln build-data`` dataset)."""

    state: str
    out_dir: Path
    config_hash: str
    built_hash: str | None = None
    built_version: Any = None

    @property
    def builds(self) -> bool:
        """Whether :func:`~.synthetic.ensure_synthetic_benchmark` builds here (else it is current or refused)."""
        return self.state in ("missing", "incomplete", "stale")

    def notice(self) -> str | None:
        """What a command says before it builds (None when nothing is built)."""
        where = self.out_dir
        if self.state == "missing":
            return (f"building the synthetic benchmark in {where} (first use; later runs reuse it; "
                    "'panovln build-data --synthetic-bench' builds it ahead)")
        if self.state == "incomplete":
            return (f"completing the synthetic benchmark in {where} (files of it are missing; the houses "
                    "still there are reused)")
        if self.state == "stale":
            return (f"note: {where} holds a synthetic benchmark of an older generator (version "
                    f"{self.built_version}, now {SYNTHETIC_VERSION}): rebuilding it there")
        return None

    def replacing_note(self) -> str | None:
        """What ``panovln build-data --synthetic-bench`` (the explicit build) says before it replaces
        a benchmark built from other settings (None otherwise)."""
        if self.state != "other":
            return None
        return (f"note: {self.out_dir} holds a synthetic benchmark built from other bench settings "
                f"({self.built_hash}, now {self.config_hash}): rebuilding it there; to keep it, stop now and "
                "pass its -c/--set bench.* settings, or --out NEW_DIR")

    def refusal(self, where: str | None = None) -> DataError | None:
        """The error of a directory no implicit build may write over (None when it may build or is current)."""
        out = self.out_dir
        if self.state == "dataset":
            return DataError(f"{out} holds a build-data dataset, not the synthetic benchmark",
                             where=where or "bench.synthetic_dir",
                             fix=f"evaluate it with --dataset {out} --split train, or point bench.synthetic_dir "
                                 "elsewhere")
        if self.state == "other":
            return DataError(f"{out} holds a synthetic benchmark built from other settings ({self.built_hash}; "
                             f"this config gives {self.config_hash}); rebuilding it would replace the episodes "
                             "other runs were made on", where=where or OTHER_SETTINGS_WHERE,
                             fix="use the settings it was built with (the -c preset, without --set overrides of "
                                 "bench.*, eval.success_distance_m or sim motion keys), pass "
                                 "--set bench.synthetic_dir=NEW_DIR to build one beside it, or rebuild it there "
                                 f"with 'panovln build-data --synthetic-bench --out {out}' and these settings "
                                 "(or delete the directory)")
        return None


def synthetic_status(cfg: Any, out_dir: str | Path | None = None) -> SyntheticStatus:
    """``out_dir`` (default ``bench.synthetic_dir``) against ``cfg``: see :class:`SyntheticStatus`."""
    out = Path(out_dir if out_dir is not None else cfg.bench.synthetic_dir)
    want = config_hash(cfg)
    if (out / BUILD_DATASET_FILE).exists():
        return SyntheticStatus("dataset", out, want)
    man = read_manifest(out)
    if not man or not man.get("config_hash"):
        return SyntheticStatus("missing", out, want)
    old, version = man.get("config_hash"), man.get("version")
    if version != SYNTHETIC_VERSION:
        return SyntheticStatus("stale", out, want, old, version)
    if old != want:
        return SyntheticStatus("other", out, want, old, version)
    state = "current" if is_current(cfg, out) else "incomplete"
    return SyntheticStatus(state, out, want, old, version)

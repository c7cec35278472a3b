"""Where a benchmark's episodes and scenes live (DESIGN §4.1): R2R-CE, RxR-CE, the synthetic
benchmark and ``panovln build-data`` dataset directories; RxR-CE language selection; the check that
an R2R-CE / RxR-CE split's scenes are on disk."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import DataError
from .format import gt_path_for, read_episodes

R2R_DIR = "R2R_VLNCE_v1-3_preprocessed"
RXR_DIR = "RxR_VLNCE_v0"

MP3D_SOURCE = ("MP3D comes from Matterport (sign the terms of use at niessner.github.io/Matterport to get "
               "download_mp.py), then 'python download_mp.py --task habitat -o DIR' and unzip mp3d_habitat.zip "
               "so that mp3d/<scan>/<scan>.glb exist")


def check_benchmark_scenes(cfg: Any) -> None:
    """Before an R2R-CE / RxR-CE run creates anything: the split's episodes and every scene they name exist.

    A :class:`DataError` names the scenes directory, the first missing scene file and how many are
    missing, where MP3D comes from and where it goes. The synthetic benchmark and build-data
    datasets carry their own scenes and are not checked here."""
    bench = cfg.bench
    if bench.dataset or bench.name not in ("r2r", "rxr"):
        return
    if cfg.sim.backend == "habitat" and getattr(cfg.sim, "habitat_scene_dataset_config", None):
        return  # habitat resolves scene ids through its dataset config
    from ..sim.base import resolve_scene_path

    paths = benchmark_paths(bench, bench.split)  # a missing episode file says where to get it
    episodes = read_episodes(paths.episodes, gt_path=None)
    if bench.name == "rxr":
        episodes = filter_languages(episodes, getattr(bench, "languages", None), where=str(paths.episodes))
    scenes = str(paths.scenes_dir)
    wanted = sorted({str(ep.scene_id) for ep in episodes[: bench.episodes or None]})
    missing = [resolve_scene_path(s, scenes) for s in wanted if not os.path.isfile(resolve_scene_path(s, scenes))]
    if missing:
        raise DataError(f"{len(missing)} of the {len(wanted)} scenes of {bench.name}/{bench.split} are missing, "
                        f"e.g. {missing[0]}", where=scenes,
                        fix=f"{MP3D_SOURCE}; put the scans under {scenes}/mp3d/ (so that {missing[0]} exists) "
                            "or pass --scenes-dir DIR (bench.scenes_dir) pointing at the directory that holds mp3d/")


def filter_languages(episodes: list, languages: Sequence[str] | None, *, where: str = "") -> list:
    """RxR-CE episodes whose ``language`` is in ``languages`` (``bench.languages``; None = all).
    A split with none left is a :class:`DataError` naming the languages it has."""
    if languages is None:
        return list(episodes)
    keep = set(languages)
    out = [e for e in episodes if e.language in keep]
    if episodes and not out:
        have = sorted({str(e.language) for e in episodes})
        raise DataError(f"no episode has a language in bench.languages {list(languages)}; this split has "
                        f"{', '.join(have)}", where=where or "bench.languages",
                        fix="set bench.languages to some of those, or null for all")
    return out


@dataclass(frozen=True)
class BenchmarkPaths:
    episodes: Path
    gt: Path | None
    scenes_dir: Path


def benchmark_paths(bench_cfg: Any, split: str | None = None, *, scenes_dir: str | None = None,
                    check: bool = True) -> BenchmarkPaths:
    """Where a benchmark's split lives (``bench.name`` = synthetic | r2r | rxr, DESIGN §4.1).

    ``scenes_dir`` defaults to ``<synthetic_dir>/scenes`` for the synthetic benchmark and to
    ``scene_datasets/`` beside ``bench.data_dir`` (``data/scene_datasets``) for R2R-CE / RxR-CE.
    With ``check`` a missing episode file is a :class:`DataError` saying where to get the data.
    """
    split = split or bench_cfg.split
    name = bench_cfg.name
    if name == "synthetic":
        root = Path(bench_cfg.synthetic_dir)
        eps = root / "episodes" / split / f"{split}.json.gz"
        scenes = Path(scenes_dir) if scenes_dir else root / "scenes"
        fix = ("build it with 'panovln build-data --synthetic-bench --out " + str(root) + "' "
               "('panovln eval' builds it automatically); splits: train, val_seen, val_dev, val_unseen")
    elif name in ("r2r", "rxr"):
        data = Path(bench_cfg.data_dir)
        if name == "r2r":
            eps = data / R2R_DIR / split / f"{split}.json.gz"
            get = ("download R2R-CE (R2R_VLNCE_v1-3_preprocessed.zip, see github.com/jacobkrantz/VLN-CE) "
                   f"and unzip it into {data}/")
        else:
            eps = data / RXR_DIR / split / f"{split}_guide.json.gz"
            get = ("download RxR-CE (RxR_VLNCE_v0.zip, see github.com/jacobkrantz/VLN-CE, branch 'rxr') "
                   f"and unzip it into {data}/")
        scenes = Path(scenes_dir or getattr(bench_cfg, "scenes_dir", None) or data.parent / "scene_datasets")
        fix = (f"{get}; MP3D scenes go under {scenes}/mp3d/; or use the built-in benchmark: "
               "--bench synthetic (or --set bench.name=synthetic)")
    else:
        from ..errors import ConfigError

        raise ConfigError(f"unknown benchmark '{name}'", where="bench.name", fix="use synthetic, r2r or rxr")
    gt = gt_path_for(eps)
    if check and not eps.exists():
        raise DataError(f"{name} episodes for split '{split}' not found", where=str(eps), fix=fix)
    return BenchmarkPaths(eps, gt if gt.exists() or not check else None, scenes)


def dataset_paths(root: str | os.PathLike, split: str) -> BenchmarkPaths:
    """Paths of a dataset directory in the benchmark layout (``panovln build-data`` output):
    ``ROOT/episodes/<split>/<split>.json.gz`` (+ ``_gt``) with scenes under ``ROOT/scenes``."""
    root = Path(root)
    eps = root / "episodes" / split / f"{split}.json.gz"
    if not eps.exists():
        have = sorted(p.name for p in (root / "episodes").glob("*") if p.is_dir()) if (root / "episodes").is_dir() else []
        raise DataError(f"no split '{split}' in dataset {root}", where=str(eps),
                        fix=(f"use --split {' / '.join(have)}" if have else
                             "point --dataset at a directory written by 'panovln build-data --out DIR'"))
    gt = gt_path_for(eps)
    return BenchmarkPaths(eps, gt if gt.exists() else None, root / "scenes")



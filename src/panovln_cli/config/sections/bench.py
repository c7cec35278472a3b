"""``bench``: which benchmark episodes to use and how to build the synthetic one.

The synthetic benchmark (``panovln build-data --synthetic-bench``, ``bench/synthetic.py``) has houses
``0 .. houses_train-1`` for the ``train`` and ``val_seen`` splits and ``houses_val_unseen`` held-out
houses for ``val_unseen``; R2R-style episodes with a start-to-goal geodesic distance in
``[min_geodesic_m, max_geodesic_m]``. The defaults build in well under two minutes on 2 cores.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from ._base import Section

SYNTHETIC_MIN_GEODESIC_M = 3.0  # R2R-style episodes: 3-20 m geodesic
SYNTHETIC_MAX_GEODESIC_M = 20.0
RXR_LANGUAGES = ("en-IN", "en-US", "hi-IN", "te-IN")  # RxR / RxR-CE instruction languages


class BenchConfig(Section):
    name: Literal["synthetic", "r2r", "rxr"] = "synthetic"
    split: str = "val_unseen"
    data_dir: str = "data/datasets"
    scenes_dir: str | None = Field(None, description="R2R-CE / RxR-CE scenes (mp3d/<scan>/<scan>.glb below it; "
                                   "'panovln eval --scenes-dir'); default: scene_datasets/ beside data_dir")
    synthetic_dir: str = "data/synthetic"
    languages: list[str] | None = Field(
        None, description="RxR-CE only: keep the episodes whose instruction language is one of these "
        f"({', '.join(RXR_LANGUAGES)}); None = all (the paper does not say; every shipped preset uses all). "
        "Applies to 'bench.name: rxr' evaluation and 'rxr:SPLIT' training sources")
    episodes: int | None = Field(None, ge=1, description="evaluate only the first N episodes")
    dataset: str | None = Field(None, description="a VLN-CE dataset directory written by 'panovln build-data' "
                                "(episodes/<split>/<split>.json.gz + scenes/); overrides bench.name")
    # synthetic benchmark generation
    build_synthetic: bool = Field(False, description="'panovln build-data' builds the synthetic benchmark "
                                  "(set by --synthetic-bench and the smoke/synthetic-bench preset)")
    seed: int = 0
    houses_train: int = Field(6, ge=1, description="houses of the train and val_seen splits")
    houses_val_unseen: int = Field(3, ge=1, description="held-out houses of the val_unseen split")
    houses_val_dev: int = Field(3, ge=0, description="held-out houses of the val_dev split (a third seed "
                                "stream): select checkpoints and settings on val_dev, report val_unseen")
    episodes_per_house: int = Field(20, ge=1, description="train episodes per train house")
    val_seen_per_house: int = Field(4, ge=0, description="val_seen episodes per train house")
    val_unseen_per_house: int | None = Field(
        None, ge=1, description="val_unseen (and val_dev) episodes per held-out house (default: "
        "episodes_per_house)")
    min_geodesic_m: float = Field(SYNTHETIC_MIN_GEODESIC_M, gt=0)
    max_geodesic_m: float = Field(SYNTHETIC_MAX_GEODESIC_M, gt=0)
    min_house_area_m2: float = Field(60.0, ge=10)
    max_house_area_m2: float = Field(160.0, le=300)
    cross_room_fraction: float = Field(0.85, ge=0, le=1,
                                       description="share of episodes whose goal is in another room than the start")
    furniture: bool = Field(True, description="place labelled landmark objects in the houses")
    ceilings: bool = Field(True, description="close the houses with ceilings")
    build_workers: int | None = Field(None, ge=1, description="processes building houses in parallel "
                                      "(default: min(2, cores)); the output does not depend on it")

    @field_validator("languages")
    @classmethod
    def _languages(cls, v: list[str] | None) -> list[str] | None:
        if v is None:
            return None
        if not v:
            raise ValueError("bench.languages is empty; list RxR-CE languages "
                             f"({', '.join(RXR_LANGUAGES)}) or leave it null for all of them")
        bad = [x for x in v if x not in RXR_LANGUAGES]
        if bad:
            raise ValueError(f"bench.languages: unknown language {', '.join(map(repr, bad))}; RxR-CE has "
                             f"{', '.join(RXR_LANGUAGES)} (null = all)")
        return list(dict.fromkeys(v))

    @model_validator(mode="after")
    def _ranges(self) -> BenchConfig:
        if self.min_geodesic_m >= self.max_geodesic_m:
            raise ValueError(f"bench.min_geodesic_m ({self.min_geodesic_m}) must be below "
                             f"bench.max_geodesic_m ({self.max_geodesic_m})")
        if self.min_house_area_m2 > self.max_house_area_m2:
            raise ValueError(f"bench.min_house_area_m2 ({self.min_house_area_m2}) must not exceed "
                             f"bench.max_house_area_m2 ({self.max_house_area_m2})")
        return self

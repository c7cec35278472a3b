"""``eval``: the episode runner (VLN-CE defaults: 3.0 m success, 500 steps)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ._base import Section

SUCCESS_DISTANCE_M = 3.0
MAX_EPISODE_STEPS = 500
ORACLE_STOP_RADIUS_M = 0.5  # the oracle stops this close to the goal (well inside 3.0 m)
EVAL_BATCH = 8  # episodes in flight per process: the tiny CPU policy's calls batch well up to ~8-16
HISTORY_CACHE_FRAMES = 16  # rendered history frames kept per episode (policies resample nearby ones)


class EvalConfig(Section):
    success_distance_m: float = Field(SUCCESS_DISTANCE_M, gt=0)
    max_steps: int = Field(MAX_EPISODE_STEPS, ge=1, description="executed actions per episode (stop included)")
    workers: int = Field(1, ge=1, description="local worker processes (episodes sharded by scene)")
    batch: int = Field(EVAL_BATCH, ge=1, description="episodes advanced together per process, their policy "
                       "calls run as one batched forward (1 = one episode at a time; reference policies "
                       "always run one at a time); records do not depend on it")
    dtw: Literal["exact", "fastdtw"] = "exact"
    render_on_demand: bool = Field(
        True, description="render only where used (current frame at each replan, history frames when "
                          "sampled); false renders the observation after every step")
    seed: int = Field(0, description="seed of the random reference policy (per episode and call)")
    oracle_stop_radius_m: float = Field(ORACLE_STOP_RADIUS_M, gt=0,
                                        description="oracle policy: stop when the goal is this close")
    forward_max_steps: int | None = Field(None, ge=1, description="forward policy: stop after this many "
                                          "forward actions (default: at the step limit)")
    history_cache_frames: int = Field(HISTORY_CACHE_FRAMES, ge=0, description="rendered history frames cached")
    fsync: bool = Field(True, description="fsync episodes.jsonl after every record")
    tracker: Literal["none", "tensorboard", "wandb"] = Field(
        "none", description="experiment tracker for the running SR/SPL and the final summary (optional extras "
        "panovln[tensorboard] / panovln[wandb]; WANDB_MODE=offline works without a network)")
    tracker_project: str = Field("panovln", description="W&B project (WANDB_PROJECT overrides)")
    metrics_tolerance: float = Field(1e-6, gt=0, description="relative tolerance when metrics are re-checked")

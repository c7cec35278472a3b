"""``train``: the optimisation recipe of Appendix A (defaults are the paper's)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ._base import Section

VISION_LR = 2e-6
LANGUAGE_LR = 2e-5
EFFECTIVE_BATCH = 128
WARMUP_RATIO = 0.03
WEIGHT_DECAY = 0.01
MAX_GRAD_NORM = 10.0
TRAIN_SEED = 42


class TrainConfig(Section):
    data: list[str] = Field(default_factory=lambda: ["synthetic:train"],
                            description="episode sources: 'synthetic:SPLIT', 'r2r:SPLIT', 'rxr:SPLIT' or a dataset dir")
    epochs: float = Field(1.0, gt=0)
    max_steps: int | None = Field(None, ge=1)
    optimizer: Literal["adamw"] = "adamw"
    fused: bool = True
    vision_lr: float = Field(VISION_LR, ge=0)
    language_lr: float = Field(LANGUAGE_LR, ge=0)
    merger_lr: float = Field(LANGUAGE_LR, ge=0)
    projector_lr: float = Field(LANGUAGE_LR, ge=0)
    schedule: Literal["cosine", "constant"] = "cosine"
    warmup_ratio: float = Field(WARMUP_RATIO, ge=0, lt=1)
    weight_decay: float = Field(WEIGHT_DECAY, ge=0)
    max_grad_norm: float = Field(MAX_GRAD_NORM, gt=0)
    precision: Literal["bf16", "fp16", "fp32"] = "bf16"
    gradient_checkpointing: bool = True
    seed: int = TRAIN_SEED
    per_device_batch: int = Field(4, ge=1)
    grad_accum: int = Field(4, ge=1)
    expected_world_size: int = Field(8, ge=1)
    effective_batch: int = Field(EFFECTIVE_BATCH, ge=1)
    auto_accum: bool = Field(True, description="adjust grad_accum so per-device x accum x world hits effective_batch")
    distributed: Literal["ddp", "fsdp"] = "ddp"
    save_every: int = Field(500, ge=1, description="atomic checkpoint every K optimizer steps (and at the end)")
    keep_checkpoints: int | None = Field(3, ge=1, description="keep the newest N step checkpoints (None: all)")
    log_every: int = Field(10, ge=1)
    tensorboard: bool = Field(False, description="same as tracker=tensorboard (kept for old configs)")
    tracker: Literal["none", "tensorboard", "wandb"] = Field(
        "none", description="experiment tracker for loss, learning rates and throughput (optional extras "
        "panovln[tensorboard] / panovln[wandb]; WANDB_MODE=offline works without a network)")
    tracker_project: str = Field("panovln", description="W&B project (WANDB_PROJECT overrides)")
    num_workers: int = Field(2, ge=0)
    frame_cache_dir: str | None = Field(None, description="rendered-frame cache (default: OUT/frames)")
    prep_workers: int | None = Field(None, ge=1, description="processes rendering the frame cache and rolling "
                                     "out the recovery data (default: min(2, cores) for one process, 1 per "
                                     "torchrun rank); the data do not depend on it")
    max_episodes: int | None = Field(None, ge=1, description="use only the first N training episodes")
    history_seed: int = Field(0, description="seed of per-sample history-frame sampling")
    position_decay: float = Field(1.0, gt=0, le=1, description="weight position i of the H-action loss by "
                                  "position_decay**i (1.0 = Eq. 1's uniform mean, the paper); below 1 the first "
                                  "actions, which must come from the inputs, carry more of the signal")
    progress_weight: float = Field(0.0, ge=0, description="weight of the auxiliary route-progress loss (MSE "
                                   "between the progress head's sigmoid and step / trajectory length) beside Eq. 1; "
                                   "needs policy.progress_head=true; 0 = off (the paper)")
    goal_room_weight: float = Field(0.0, ge=0, description="weight of the auxiliary goal-room loss (binary cross "
                                    "entropy of the goal-room head against 'this state lies inside the room that "
                                    "holds the episode's goal', from the house sidecar) beside Eq. 1; needs "
                                    "policy.goal_room_head=true and synthetic houses; 0 = off (the paper)")
    curriculum_steps: int = Field(0, ge=0, description="curriculum by route length (training/curriculum.py): "
                                  "the first N optimizer steps draw their batches from the shortest routes, "
                                  "competence sqrt-growing from curriculum_start to all samples; 0 = off (the paper)")
    curriculum_start: float = Field(0.25, gt=0, le=1, description="fraction of the samples (shortest routes "
                                    "first) open at step 0 of the curriculum")
    mirror_augment: bool = Field(False, description="left-right mirror augmentation (training/mirror_augment.py): "
                                 "every training state also appears as its mirror image — frames and range flipped "
                                 "about the heading, 'left'/'right' swapped in the instruction and the target "
                                 "actions — so each epoch holds both; off in the paper presets")
    recovery_rollouts: int = Field(0, ge=0, description="DART-style recovery data: noisy expert roll-outs per "
                                   "training episode, labelled by the expert (training/recovery.py); 0 = off")
    recovery_noise: float = Field(0.08, ge=0, lt=1, description="per-step probability of starting a burst of "
                                  "random moves in a recovery roll-out")
    recovery_burst: int = Field(6, ge=1, description="longest burst of random moves (uniform 1..N)")
    stop_radius_m: float | None = Field(None, gt=0, description="stop-region labels (training/stop_region.py): "
                                        "every H-action target is cut with a stop at the first state of its "
                                        "trajectory within this geodesic distance of the goal, the target of an "
                                        "expert that stops there (the shortest-path expert stops within 0.25 m; "
                                        "must be below eval.success_distance_m); None = the expert's own labels")
    dagger_rounds: int = Field(0, ge=0)
    dagger_beta: list[float] = Field(default_factory=lambda: [0.5])
    dagger_episodes: int | None = Field(None, ge=1, description="roll out this many training episodes per "
                                        "DAgger round (drawn with train.seed; default: all)")
    dagger_balance: bool = Field(False, description="class-balanced DAgger aggregate: each round keeps a seeded "
                                 "subset of its new states whose first-action shares (stop / forward / left / "
                                 "right) equal those of the behaviour-cloning data, instead of all of them; "
                                 "off = plain DAgger (the paper has no DAgger)")
    dagger_init: str | None = Field(None, description="start the DAgger rounds from this policy checkpoint "
                                    "instead of an expert (behaviour-cloning) phase; needs train.dagger_rounds > 0")
    dagger_rollout_policy: str | None = Field(None, description="roll out with this policy checkpoint instead "
                                              "of the one being trained (DAgger on another policy's visited "
                                              "states, e.g. a stop verifier trained where the navigator it "
                                              "serves goes and stops); the states where it stopped are labelled "
                                              "too; default: the policy being trained (plain DAgger)")
    dagger_rollout_verifier: str | None = Field(None, description="the stop verifier (policy.stop_verifier) "
                                                "of train.dagger_rollout_policy during the roll-outs")
    dagger_rollout_verifier_threshold: float = Field(0.5, gt=0, lt=1, description="its threshold "
                                                     "(policy.stop_verifier_threshold)")

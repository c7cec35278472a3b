extends: base/cpu
description: >-
  CPU training of the tiny Qwen3.5 policy (same transformers classes, random init) with decision-centric
  sampling and H=18, on the train split of a 30-house synthetic benchmark (the default benchmark's 6
  train houses plus 24 more from the same generator and seed; the val_unseen houses stay held out).
  The recipe of Appendix A scaled down by config only: a random-init tiny model needs larger learning
  rates and many more updates than fine-tuning a 4B VLM. 64-dim text attention heads: with Qwen3.5's q/k
  norms a 32-dim head cannot attend sharply enough to pick the instruction's words out of ~270 tokens,
  and learns to use the text several times slower. 6,000 updates, about 30 minutes on 2 cores (plus ~10 minutes, once, to build the benchmark and render its frames). To train on
  another synthetic directory, set all bench.* keys of that benchmark (otherwise it is rebuilt with
  these 30-house settings).
bench:
  synthetic_dir: data/synthetic-train30
  houses_train: 30
  episodes_per_house: 30
  val_seen_per_house: 0
  val_unseen_per_house: 1
  houses_val_dev: 0
policy:
  tiny: true
  tiny_size:
    text_hidden: 64
    text_layers: 2
    text_head_dim: 64
    vision_hidden: 64
    vision_depth: 1
    linear_attention: false
  horizon: 18
  observation: erp
  history_max_frames: 4
  geometry:
    encoder: none
data:
  sampling: decision
  stride: 6
train:
  data: ["synthetic:train"]
  epochs: 5
  max_steps: 6000
  per_device_batch: 8
  grad_accum: 1
  effective_batch: 8
  vision_lr: 3.0e-3
  language_lr: 3.0e-3
  merger_lr: 3.0e-3
  projector_lr: 3.0e-3
  warmup_ratio: 0.03
  precision: fp32
  gradient_checkpointing: false
  fused: false
  num_workers: 0
  save_every: 1000
  keep_checkpoints: 20
  log_every: 10

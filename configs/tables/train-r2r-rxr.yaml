extends: base/default
description: >-
  Paper training recipe (Appendix A): Qwen3.5-4B + frozen PanoVGGT, fusion after the merger, H=18,
  decision-centric sampling (stride 6 + turn onsets + termination) on R2R-CE + RxR-CE train,
  fused AdamW, LR 2e-6 vision / 2e-5 language, merger, projector, cosine with 3% warmup,
  weight decay 0.01, clip 10, bf16, gradient checkpointing, seed 42, one epoch,
  effective batch 128 = 8 GPUs x 4 x 4 accumulation.
sim:
  backend: habitat  # the paper's simulator for R2R-CE / RxR-CE (training frames and evaluation)
  scenes_dir: data/scene_datasets
bench:
  split: val_unseen
  data_dir: data/datasets
policy:
  backbone: qwen3_5
  model_id: Qwen/Qwen3.5-4B
  dtype: float32
  device: auto
  horizon: 18
  observation: erp
  geometry:
    encoder: panovggt
data:
  sampling: decision
  stride: 6
train:
  data: ["r2r:train", "rxr:train"]
  epochs: 1
  per_device_batch: 4
  grad_accum: 4
  expected_world_size: 8
  effective_batch: 128
  precision: bf16
  gradient_checkpointing: true
  fused: true
  distributed: ddp
  num_workers: 8
  save_every: 500
  tensorboard: false

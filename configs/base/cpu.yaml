extends: base/default
description: CPU scale - tiny same-architecture models, small ERPs, synthetic benchmark, no download
sim:
  erp_height: 240
eval:
  workers: 2  # both cores of a 2-core machine: the main job's 60 episodes in 4 min 20 s instead of 6 min 51 s (issue 15)
policy:
  tiny: true
  dtype: float32
  device: cpu
  attn_implementation: sdpa
  current_erp_size: [256, 128]
  history_erp_size: [128, 64]
  geometry:
    tiny: true
    input_size: [252, 126]
train:
  precision: fp32
  gradient_checkpointing: false
  fused: false
  per_device_batch: 4
  grad_accum: 1
  expected_world_size: 1
  effective_batch: 4
  num_workers: 0

extends: smoke/train-tiny-depth
description: >-
  smoke/train-tiny-depth with two changes that the depth readout probe (benchmarks/probe_policy.py) points
  to: (1) the depth patch features carry their position (sin/cos of longitude and latitude,
  policy.geometry.positional), as a learned encoder's tokens do, so the fusion MLP can tell a wall ahead
  from a wall behind; (2) the vision tower and merger learn 10x slower than the language model, the
  paper's vision/language ratio (2e-6 vs 2e-5), which keeps the merged tokens from growing ~300x and
  swamping the alpha = 0.2 geometry residual. 20,000 updates (resumable: panovln train ... --resume).
policy:
  geometry:
    positional: true
train:
  max_steps: 20000
  epochs: 20
  vision_lr: 3.0e-4
  merger_lr: 3.0e-4

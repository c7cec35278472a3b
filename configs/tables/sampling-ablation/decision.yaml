extends: tables/train-r2r-rxr
description: >-
  Training-state sampling ablation (Table sampling_ablation): stride-6 grid + sustained-turn onsets + near-termination states,
  geometry-free H=18, 4,000 updates, six-action execution at evaluation.
policy:
  horizon: 18
  observation: erp
  geometry:
    encoder: none
data:
  sampling: decision
train:
  max_steps: 4000
cge:
  strategy: fixed
  fixed_k: 6

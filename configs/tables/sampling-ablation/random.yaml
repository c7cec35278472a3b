extends: tables/train-r2r-rxr
description: >-
  Training-state sampling ablation (Table sampling_ablation): random starts (the H=18 ERP run of the horizon ablation),
  geometry-free H=18, 4,000 updates, six-action execution at evaluation.
policy:
  horizon: 18
  observation: erp
  geometry:
    encoder: none
data:
  sampling: random
train:
  max_steps: 4000
cge:
  strategy: fixed
  fixed_k: 6

# Horizon ablation (paper Figure "action_horizon"), the settings every point shares: geometry-free,
# random-start sampling, the same VLM and visual-token budget, 4,000 updates; evaluation executes a
# fixed six actions per call. The varied settings are flags of commands/table_horizon_ablation.sh:
# 'panovln train --horizon H --observation erp|perspective' (H in 1 2 4 8 12 18 24) and, at
# evaluation, the same values as '--set policy.horizon=H --set policy.observation=OBS'.
extends: tables/train-r2r-rxr
description: >-
  Horizon ablation (Figure "action_horizon"), shared settings: geometry-free, random-start sampling,
  4,000 updates, six actions per call at evaluation; H and the observation are flags (--horizon, --observation).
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

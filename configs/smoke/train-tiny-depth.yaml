extends: smoke/train-tiny-recovery
description: >-
  smoke/train-tiny-recovery plus geometry: the simulator's rendered panoramic range (the ground-truth
  upper bound of a depth-based geometry encoder) through a fixed 16-px patch featuriser and the paper's
  fusion (2x2 grouping, RMSNorm + MLP, alpha = 0.2 residual on the current frame's merged tokens).
  Needs a simulator at evaluation (no depth on the robot's RGB camera).
policy:
  geometry:
    encoder: depth
    input_size: [256, 128]
    fusion_hidden: 128

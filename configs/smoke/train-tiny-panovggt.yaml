extends: smoke/train-tiny-recovery
description: >-
  smoke/train-tiny-recovery plus geometry from RGB alone: the tiny PanoVGGT aggregator pretrained on
  synthetic RGB -> range panoramas by smoke/pretrain-panovggt-tiny (commands/pretrain_panovggt_tiny.sh),
  frozen, through the paper's fusion (2x2 grouping, RMSNorm + MLP, alpha = 0.2 residual on the current
  frame's merged tokens). Unlike smoke/train-tiny-depth it needs no depth at evaluation (a robot's RGB
  camera is enough). Run the pretraining first: the checkpoint below is its output.
policy:
  geometry:
    encoder: panovggt
    tiny: true
    input_size: [252, 126]
    checkpoint: checkpoints/panovggt-tiny-depth/panovggt-tiny-depth.safetensors  # shipped; the recipe writes runs/panovggt-tiny-depth/
    fusion_hidden: 128

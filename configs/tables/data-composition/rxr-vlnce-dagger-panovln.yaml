# Evaluation preset. policy.checkpoint is a placeholder: train it with 'panovln train -c
# tables/data-composition/vlnce-dagger-panovln' (or TRAIN=1 in the table's recipe), put or symlink
# it at checkpoints/panovln-qwen3.5-4b, or pass --checkpoint DIR to panovln eval.
extends: tables/data-composition/vlnce-dagger-panovln
description: Table "Training data composition", row R2R + RxR + DAgger + PanoVLN, RxR-CE val_unseen; checkpoint placeholder checkpoints/panovln-qwen3.5-4b
bench:
  name: rxr
policy:
  checkpoint: checkpoints/panovln-qwen3.5-4b  # placeholder: your trained checkpoint
  dtype: bfloat16

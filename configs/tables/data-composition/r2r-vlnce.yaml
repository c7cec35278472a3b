# Evaluation preset. policy.checkpoint is a placeholder: train it with 'panovln train -c
# tables/data-composition/vlnce' (or TRAIN=1 in the table's recipe), put or symlink it at
# checkpoints/panovln-r2r-rxr-qwen3.5-4b, or pass --checkpoint DIR to panovln eval.
extends: tables/data-composition/vlnce
description: Table "Training data composition", row R2R + RxR, R2R-CE val_unseen; checkpoint placeholder checkpoints/panovln-r2r-rxr-qwen3.5-4b
bench:
  name: r2r
policy:
  checkpoint: checkpoints/panovln-r2r-rxr-qwen3.5-4b  # placeholder: your trained checkpoint
  dtype: bfloat16

# Evaluation preset. policy.checkpoint is a placeholder: train it with 'panovln train -c
# tables/geometry-encoder/none' (or TRAIN=1 in the table's recipe), put or symlink it at
# checkpoints/panovln-qwen3.5-4b-geomfree-h18, or pass --checkpoint DIR to panovln eval.
extends: tables/geometry-encoder/none
description: Table "Geometry encoder comparison", row None, RxR-CE val_unseen; checkpoint placeholder checkpoints/panovln-qwen3.5-4b-geomfree-h18
bench:
  name: rxr
policy:
  checkpoint: checkpoints/panovln-qwen3.5-4b-geomfree-h18  # placeholder: your trained checkpoint
  dtype: bfloat16

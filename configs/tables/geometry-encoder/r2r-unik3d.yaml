# Evaluation preset. policy.checkpoint is a placeholder: train it with 'panovln train -c
# tables/geometry-encoder/unik3d' (or TRAIN=1 in the table's recipe), put or symlink it at
# checkpoints/panovln-unik3d-qwen3.5-4b, or pass --checkpoint DIR to panovln eval.
extends: tables/geometry-encoder/unik3d
description: Table "Geometry encoder comparison", row UniK3D, R2R-CE val_unseen; checkpoint placeholder checkpoints/panovln-unik3d-qwen3.5-4b
bench:
  name: r2r
policy:
  checkpoint: checkpoints/panovln-unik3d-qwen3.5-4b  # placeholder: your trained checkpoint
  dtype: bfloat16

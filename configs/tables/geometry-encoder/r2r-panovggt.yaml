# Evaluation preset. policy.checkpoint is a placeholder: train it with 'panovln train -c
# tables/geometry-encoder/panovggt' (or TRAIN=1 in the table's recipe), put or symlink it at
# checkpoints/panovln-r2r-rxr-qwen3.5-4b, or pass --checkpoint DIR to panovln eval.
extends: tables/geometry-encoder/panovggt
description: Table "Geometry encoder comparison", row PanoVGGT (Ours), R2R-CE val_unseen; checkpoint placeholder checkpoints/panovln-r2r-rxr-qwen3.5-4b
bench:
  name: r2r
policy:
  checkpoint: checkpoints/panovln-r2r-rxr-qwen3.5-4b  # placeholder: your trained checkpoint
  dtype: bfloat16

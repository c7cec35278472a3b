# Evaluation preset. policy.checkpoint is a placeholder: train it with 'panovln train -c
# tables/backbone/qwen3-vl-4b' (or TRAIN=1 in the table's recipe), put or symlink it at
# checkpoints/panovln-qwen3-vl-4b, or pass --checkpoint DIR to panovln eval.
extends: tables/backbone/qwen3-vl-4b
description: Table "VLM backbone comparison", row Qwen3-VL-4B, R2R-CE val_unseen; checkpoint placeholder checkpoints/panovln-qwen3-vl-4b
bench:
  name: r2r
policy:
  checkpoint: checkpoints/panovln-qwen3-vl-4b  # placeholder: your trained checkpoint
  dtype: bfloat16

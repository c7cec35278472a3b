# Evaluation preset. policy.checkpoint is a placeholder: train it with 'panovln train -c
# tables/main/panovln-dagger-only' (or TRAIN=1 in the table's recipe), put or symlink it at
# checkpoints/panovln-dagger-only-qwen3.5-4b, or pass --checkpoint DIR to panovln eval.
extends: tables/main/panovln-dagger-only
description: Table "Simulation benchmark comparison", row "PanoVLN† (Ours)" (R2R-CE + RxR-CE + DAgger only), RxR-CE val_unseen; checkpoint placeholder checkpoints/panovln-dagger-only-qwen3.5-4b
bench:
  name: rxr
policy:
  checkpoint: checkpoints/panovln-dagger-only-qwen3.5-4b  # placeholder: your trained checkpoint
  dtype: bfloat16

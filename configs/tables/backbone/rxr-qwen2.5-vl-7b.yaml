# Evaluation preset. policy.checkpoint is a placeholder: train it with 'panovln train -c
# tables/backbone/qwen2.5-vl-7b' (or TRAIN=1 in the table's recipe), put or symlink it at
# checkpoints/panovln-qwen2.5-vl-7b, or pass --checkpoint DIR to panovln eval.
extends: tables/backbone/qwen2.5-vl-7b
description: Table "VLM backbone comparison", row Qwen2.5-VL-7B, RxR-CE val_unseen; checkpoint placeholder checkpoints/panovln-qwen2.5-vl-7b
bench:
  name: rxr
policy:
  checkpoint: checkpoints/panovln-qwen2.5-vl-7b  # placeholder: your trained checkpoint
  dtype: bfloat16

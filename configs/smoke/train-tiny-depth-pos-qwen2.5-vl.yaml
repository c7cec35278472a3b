extends: smoke/train-tiny-depth-pos
description: >-
  smoke/train-tiny-depth-pos with the tiny random-init Qwen2.5-VL backbone (policy.backbone: qwen2_5_vl, the
  same hidden sizes and layers) instead of Qwen3.5. Two things cannot stay as they are: Qwen2.5-VL derives
  its text head size from hidden / heads (64 / 4 = 16, not smoke/train-tiny's 64: text_head_dim unset),
  and its merged tokens cover 28 px, not 32, so the ERPs are 224x112 and 112x56 to keep Qwen3.5's budget,
  24 + 4 x 8 = 56 visual tokens per call (the CPU backbone table of commands/cpu_paper.sh).
policy:
  backbone: qwen2_5_vl
  tiny_size:
    text_head_dim: null
  current_erp_size: [224, 112]
  history_erp_size: [112, 56]

extends: smoke/train-tiny-depth-pos
description: >-
  smoke/train-tiny-depth-pos with the tiny random-init Qwen3-VL backbone (policy.backbone: qwen3_vl, the
  same tiny_size, 32-px merged tokens, so the same 56 visual tokens per call) instead of Qwen3.5: the CPU
  backbone table of commands/cpu_paper.sh.
policy:
  backbone: qwen3_vl

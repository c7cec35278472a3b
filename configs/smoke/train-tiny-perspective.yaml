extends: smoke/train-tiny
description: >-
  smoke/train-tiny with the perspective baseline's observation (policy.observation: perspective, the
  90-degree forward view) at the ERP policy's visual-token budget: a 192x128 current view and 128x64
  history views make 24 + 4 x 8 = 56 merged tokens per call, as the 256x128 / 128x64 ERPs do after the
  20-degree pole crop (the CPU horizon table of commands/cpu_paper.sh).
policy:
  observation: perspective
  perspective_current_size: [192, 128]
  perspective_history_size: [128, 64]

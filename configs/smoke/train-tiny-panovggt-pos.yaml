extends: smoke/train-tiny-panovggt
description: >-
  The shipped navigator's recipe (smoke/train-tiny-depth-pos: vision tower and merger at a tenth of the
  language model's learning rate, the paper's ratio, and 20,000 updates) with geometry from RGB alone:
  the frozen tiny PanoVGGT of smoke/train-tiny-panovggt instead of the simulator's depth. Its tokens
  already carry their position (PanoVGGT's positional embeddings), so only the learning rates and the
  schedule change. An RGB policy: it also serves the robot. 20,000 updates (resumable: panovln train
  ... --resume).
train:
  max_steps: 20000
  epochs: 20
  vision_lr: 3.0e-4
  merger_lr: 3.0e-4

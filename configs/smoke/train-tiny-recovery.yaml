extends: smoke/train-tiny
description: >-
  smoke/train-tiny plus recovery data (DART-style): one noisy expert roll-out per training episode (bursts
  of 1-6 random moves started with probability 0.08 per step), the visited states labelled by the
  expert, so the policy learns to recover from states the expert never visits (facing a wall, past a
  door). Frames are cached in data/frames-train30, shared with the other train-tiny variants.
train:
  recovery_rollouts: 1
  recovery_noise: 0.08
  recovery_burst: 6
  frame_cache_dir: data/frames-train30

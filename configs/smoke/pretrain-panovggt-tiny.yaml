extends: base/cpu
description: >-
  Pretrain the tiny PanoVGGT aggregator (126x252 input, 9x18 grid, 64-d) as a geometry encoder
  ('panovln train --geometry-pretrain'): RGB -> range panoramas rendered at random navigable points and
  headings of the 30 train houses of smoke/train-tiny's benchmark (48 each), a per-patch depth head on
  log range (L1 + scale-invariant), 8,000 AdamW steps of 16 panoramas; measured on the 3 val_dev houses
  of the default benchmark (data/synthetic), which it never sees. About 15 minutes on 1 CPU core (the
  benchmarks already built). The policy then fuses it frozen, as the paper freezes PanoVGGT:
  --set policy.geometry.encoder=panovggt --set policy.geometry.tiny=true
  --set policy.geometry.checkpoint=runs/panovggt-tiny-depth/panovggt-tiny-depth.safetensors
  (the smoke/train-tiny-panovggt preset).
bench:  # smoke/train-tiny's benchmark: the same keys, so it is reused, never rebuilt
  synthetic_dir: data/synthetic-train30
  houses_train: 30
  episodes_per_house: 30
  val_seen_per_house: 0
  val_unseen_per_house: 1
  houses_val_dev: 0
policy:
  geometry:
    encoder: panovggt
    tiny: true
    input_size: [252, 126]
geometry_pretrain:
  out: runs/panovggt-tiny-depth
  val_bench:  # the default benchmark (base/cpu's bench settings): its val_dev houses are unseen here
    synthetic_dir: data/synthetic
  steps: 8000
  batch: 16
  lr: 1.0e-3
  train_samples_per_house: 48
  val_samples_per_house: 32
  save_every: 500
  log_every: 25
  seed: 0

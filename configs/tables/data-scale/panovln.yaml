# Figure "Training data comparison" (data scale), series Ours: N trajectories of our decision-
# centric data (data/panovln/episodes/train from 'panovln build-data -c tables/main/build-data') on
# top of R2R-CE + RxR-CE, PanoVGGT + CGE, no DAgger, R2R-CE val_unseen.
extends: tables/main/base
description: 'Figure "Training data comparison", series Ours: R2R-CE + RxR-CE + N of our trajectories, no DAgger, R2R-CE eval'
sim:
  scenes_dir: data/scene_datasets/hm3d/train
bench:
  name: r2r
train:
  data: ["r2r:train", "rxr:train", "data/panovln/episodes/train"]
  dagger_rounds: 0
replay:
  data_source: PanoVLN (ours)

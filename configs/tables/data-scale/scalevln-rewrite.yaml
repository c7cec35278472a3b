# Figure "Training data comparison" (data scale), series ScaleVLN-rewrite: the ScaleVLN routes with
# instructions regenerated and verified by our pipeline ('panovln build-data -c tables/data-
# scale/rewrite-scalevln --out data/scalevln-rewrite', rewrite mode), N trajectories on top of
# R2R-CE + RxR-CE, PanoVGGT + CGE, no DAgger, R2R-CE val_unseen.
extends: tables/data-scale/scalevln
description: 'Figure "Training data comparison", series ScaleVLN-rewrite: ScaleVLN routes with our instructions, no DAgger, R2R-CE eval'
train:
  data: ["r2r:train", "rxr:train", "data/scalevln-rewrite/episodes/train"]
replay:
  data_source: ScaleVLN-rewrite

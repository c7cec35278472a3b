# Figure "Training data comparison" (data scale), series ScaleVLN: R2R-CE + RxR-CE train plus N
# ScaleVLN trajectories (matched counts via 'SOURCE@N', see commands/figure_data_scale.sh), PanoVGGT
# + CGE, no DAgger, evaluated on R2R-CE val_unseen. ScaleVLN is external: convert it to the VLN-CE
# format (DESIGN §4.1) in data/scalevln/episodes/train/train.json.gz (+ train_gt.json.gz), scene ids
# relative to data/scene_datasets (e.g. hm3d/train/00000-kfPV7w3FaU5/kfPV7w3FaU5.basis.glb).
extends: tables/main/base
description: 'Figure "Training data comparison", series ScaleVLN: R2R-CE + RxR-CE + N ScaleVLN trajectories, no DAgger, R2R-CE eval'
sim:
  scenes_dir: data/scene_datasets
bench:
  name: r2r
train:
  data: ["r2r:train", "rxr:train", "data/scalevln/episodes/train"]
  dagger_rounds: 0
replay:
  data_source: ScaleVLN

# Training preset of the full PanoVLN model (Table "Simulation benchmark comparison", row "PanoVLN
# (Ours)"; Qwen3.5-4B + PanoVGGT + CGE, H=18): R2R-CE + RxR-CE train with DAgger, plus our decision-
# centric data (98K trajectories over 800 HM3D scenes) built by 'panovln build-data -c
# tables/main/build-data --out data/panovln' into data/panovln/episodes/train (scene ids relative to
# data/scene_datasets/hm3d/train, hence sim.scenes_dir). Evaluate with
# tables/main/{r2r,rxr}-panovln.
extends: tables/main/panovln-dagger-only
description: 'Table "Simulation benchmark comparison", row PanoVLN (training): R2R-CE + RxR-CE + DAgger + our data'
sim:
  scenes_dir: data/scene_datasets/hm3d/train
train:
  data: ["r2r:train", "rxr:train", "data/panovln/episodes/train"]

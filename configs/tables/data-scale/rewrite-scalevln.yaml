# Builds ScaleVLN-rewrite for Figure "Training data comparison": 'panovln build-data' in rewrite
# mode (data.rewrite) keeps the ScaleVLN routes of data/scalevln/episodes/train/train.json.gz and
# regenerates their instructions with Qwen3.8-27B (data.vlm endpoint), motion / choice / stop
# verification and local revision; unverifiable episodes are dropped and counted.
extends: tables/main/base
description: Builds ScaleVLN-rewrite for Figure "Training data comparison" (build-data rewrite mode over the ScaleVLN episodes)
sim:
  scenes_dir: data/scene_datasets
data:
  rewrite: data/scalevln/episodes/train/train.json.gz
  scenes_dir: data/scene_datasets
  generator: vlm
  workers: 8

# Builds the PanoVLN training data of §3.3 (the "PanoVLN" source of Table "Simulation benchmark
# comparison", Table "Training data composition" and Figure "Training data comparison") at paper
# scale: 800 HM3D train scenes x 123 routes (~98K trajectories) through branching points, rendering-
# quality / replay / visibility checks, near-duplicate removal, instructions from Qwen3.8-27B behind
# an OpenAI-compatible endpoint (data.vlm.base_url, key in $OPENAI_API_KEY) with motion / choice /
# stop verification and local revision. Run 'panovln build-data -c tables/main/build-data --out
# data/panovln' (resumable).
extends: tables/main/base
description: 'Our decision-centric data for Table "Simulation benchmark comparison" (PanoVLN): 800 HM3D scenes x 123 routes, Qwen3.8-27B instructions'
sim:
  scenes_dir: data/scene_datasets/hm3d/train
data:
  scenes_dir: data/scene_datasets/hm3d/train
  scenes: 800
  routes_per_scene: 123
  generator: vlm
  workers: 8

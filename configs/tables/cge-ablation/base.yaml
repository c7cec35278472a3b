# Paper Table "Execution strategy comparison": the same geometry-free H=18 PanoVLN checkpoint
# (Qwen3.5-4B, one epoch with our sampling) evaluated on val_unseen in habitat-sim. Every row is this
# preset plus flags (commands/table_cge_ablation.sh): --bench r2r|rxr and --fixed K (K = 1, 6, 12,
# 18), --random --set cge.random_max=18, or --cge (B = 1.2, E_min = 4).
extends: base/default
description: >-
  Table "Execution strategy comparison": geometry-free H=18 checkpoint (placeholder checkpoints/panovln-qwen3.5-4b-geomfree-h18)
  on val_unseen; rows are flags --bench, --fixed K / --random / --cge
sim:
  backend: habitat
  scenes_dir: data/scene_datasets
bench:
  split: val_unseen
  data_dir: data/datasets
policy:
  name: panovln
  checkpoint: checkpoints/panovln-qwen3.5-4b-geomfree-h18  # placeholder: your trained checkpoint
  horizon: 18
  geometry:
    encoder: none
eval:
  success_distance_m: 3.0
  max_steps: 500
  dtw: exact

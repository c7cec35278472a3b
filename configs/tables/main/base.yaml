# Shared paper-scale PanoVLN setting (Appendix A, Table "Default PanoVLN settings"): Qwen3.5-4B +
# frozen PanoVGGT (last aggregator layer, 2x2 grouping, RMSNorm + MLP 8192-4096-2560, alpha 0.2),
# H=18 greedy, CGE B=1.2 / E_min=4, decision-centric sampling (stride 6 + turn onsets +
# termination), the Appendix A optimiser recipe of tables/train-r2r-rxr, trained on R2R-CE + RxR-CE
# train without DAgger; evaluation on val_unseen in habitat-sim (3.0 m success, 500 steps, exact
# nDTW). This is the row "R2R + RxR" of Table "Training data composition" and "PanoVGGT" of Table
# "Geometry encoder comparison"; the table presets extend it.
extends: tables/train-r2r-rxr
description: 'Shared PanoVLN setting (Appendix A): Qwen3.5-4B + PanoVGGT, H=18, CGE, R2R-CE + RxR-CE train; = Table "Training data composition", row R2R + RxR'
seed: 42
sim:
  backend: habitat
  scenes_dir: data/scene_datasets
bench:
  split: val_unseen
  data_dir: data/datasets
policy:
  name: panovln
  backbone: qwen3_5
  model_id: Qwen/Qwen3.5-4B
  horizon: 18
  decoding: greedy
  observation: erp
  current_erp_size: [960, 480]
  history_erp_size: [448, 224]
  pole_crop_deg: 20.0
  history_max_frames: 10
  history_window: 100
  geometry:
    encoder: panovggt
    input_size: [1036, 518]
    alpha: 0.2
    group: 2
data:
  sampling: decision
  stride: 6
train:
  data: ["r2r:train", "rxr:train"]
  epochs: 1
  dagger_rounds: 0
cge:
  strategy: cge
  budget: 1.2
  min_execution: 4
eval:
  success_distance_m: 3.0
  max_steps: 500
  dtw: exact

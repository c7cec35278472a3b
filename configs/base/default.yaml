description: Paper defaults (Appendix A) on the embedded mesh simulator and the synthetic benchmark
seed: 42
sim:
  backend: mesh
policy:
  backbone: qwen3_5
  model_id: Qwen/Qwen3.5-4B
  horizon: 18
  current_erp_size: [960, 480]
  history_erp_size: [448, 224]
  pole_crop_deg: 20.0
  history_max_frames: 10
  history_window: 100
  geometry:
    encoder: panovggt
    input_size: [1036, 518]
    alpha: 0.2
cge:
  strategy: cge
  budget: 1.2
  min_execution: 4
eval:
  success_distance_m: 3.0
  max_steps: 500

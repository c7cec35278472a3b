name: smoke/train-tiny-depth-pos
description: 'smoke/train-tiny-depth with two changes that the depth readout probe (benchmarks/probe_policy.py)
  points to: (1) the depth patch features carry their position (sin/cos of longitude and latitude, policy.geometry.positional),
  as a learned encoder''s tokens do, so the fusion MLP can tell a wall ahead from a wall behind; (2) the
  vision tower and merger learn 10x slower than the language model, the paper''s vision/language ratio
  (2e-6 vs 2e-5), which keeps the merged tokens from growing ~300x and swamping the alpha = 0.2 geometry
  residual. 20,000 updates (resumable: panovln train ... --resume).'
seed: 42
sim: {backend: mesh, scenes_dir: data/scene_datasets, erp_height: 240, depth: true, perspective_hfov_deg: 90.0,
  perspective_width: 640, perspective_height: 480, forward_step_m: 0.25, turn_angle_deg: 15.0, agent_radius_m: 0.1,
  agent_height_m: 1.5, camera_height_m: 1.25, allow_sliding: true, grid_cell_m: 0.05, max_step_height_m: 0.2,
  threads: null, gpu_device_id: 0, erp_sampling: full, scene_up_axis: auto, nav_snap_m: 1.0, nav_level_tolerance_m: 1.0,
  nav_inside_test: true, scene_cache: 2, habitat_scene_dataset_config: null, habitat_erp_forward: center,
  habitat_navmesh_recompute: false}
bench: {name: synthetic, split: val_unseen, data_dir: data/datasets, scenes_dir: null, synthetic_dir: data/synthetic-train30,
  languages: null, episodes: null, dataset: null, build_synthetic: false, seed: 0, houses_train: 30, houses_val_unseen: 3,
  houses_val_dev: 0, episodes_per_house: 30, val_seen_per_house: 0, val_unseen_per_house: 1, min_geodesic_m: 3.0,
  max_geodesic_m: 20.0, min_house_area_m2: 60.0, max_house_area_m2: 160.0, cross_room_fraction: 0.85,
  furniture: true, ceilings: true, build_workers: null}
policy:
  name: panovln
  checkpoint: null
  backbone: qwen3_5
  model_id: Qwen/Qwen3.5-4B
  tiny: true
  tiny_size: {text_hidden: 128, text_layers: 2, text_head_dim: 64, vision_hidden: 64, vision_depth: 1,
    linear_attention: false}
  dtype: float32
  device: cpu
  attn_implementation: sdpa
  horizon: 18
  observation: erp
  perspective_hfov_deg: 90.0
  current_erp_size: [256, 128]
  history_erp_size: [128, 64]
  pole_crop_deg: 20.0
  history_max_frames: 4
  history_window: 100
  history_sampling: grid
  history_cache: true
  prefix_cache: true
  image_min_pixels: 1024
  image_max_pixels: 16777216
  cpu_threads: null
  perspective_current_size: [640, 480]
  perspective_history_size: [320, 240]
  decoding: greedy
  stop_min_confidence: null
  stop_verifier: null
  stop_verifier_threshold: 0.5
  stop_verifier_confirm: null
  stop_verifier_confirm_q: 0.1
  mirror_tta: false
  ensemble: []
  geometry:
    encoder: depth
    checkpoint: null
    tiny: true
    input_size: [256, 128]
    alpha: 0.2
    fusion_hidden: 128
    group: 2
    pretrained: true
    allow_pickle: false
    code_dir: null
    positional: true
    zero_init: false
    range_from_rgb: null
  progress_head: false
  goal_room_head: false
  seed: 42
cge: {strategy: cge, budget: 1.2, min_execution: 4, fixed_k: 6, random_min: 1, random_max: null, seed: 0}
train:
  data: ['synthetic:train']
  epochs: 20.0
  max_steps: 20000
  optimizer: adamw
  fused: false
  vision_lr: 0.0003
  language_lr: 0.003
  merger_lr: 0.0003
  projector_lr: 0.003
  schedule: cosine
  warmup_ratio: 0.03
  weight_decay: 0.01
  max_grad_norm: 10.0
  precision: fp32
  gradient_checkpointing: false
  seed: 42
  per_device_batch: 8
  grad_accum: 1
  expected_world_size: 1
  effective_batch: 8
  auto_accum: true
  distributed: ddp
  save_every: 1000
  keep_checkpoints: 20
  log_every: 10
  tensorboard: false
  tracker: none
  tracker_project: panovln
  num_workers: 0
  frame_cache_dir: data/frames-train30
  prep_workers: null
  max_episodes: null
  history_seed: 0
  position_decay: 1.0
  progress_weight: 0.0
  goal_room_weight: 0.0
  curriculum_steps: 0
  curriculum_start: 0.25
  mirror_augment: false
  recovery_rollouts: 1
  recovery_noise: 0.08
  recovery_burst: 6
  stop_radius_m: null
  dagger_rounds: 0
  dagger_beta: [0.5]
  dagger_episodes: null
  dagger_balance: false
  dagger_init: null
  dagger_rollout_policy: null
  dagger_rollout_verifier: null
  dagger_rollout_verifier_threshold: 0.5
data:
  scenes: 20
  scenes_dir: null
  workers: 1
  seed: 0
  routes_per_scene: 30
  min_branching_points: 2
  min_branching_density: 4.0
  max_candidates_per_route: 20
  baseline_routes_per_scene: 20
  decision_range_m: 3.5
  decision_leg_m: 3.0
  goal_within_m: 2.5
  max_decisions: 8
  generate_houses: true
  house_min_area_m2: 60.0
  house_max_area_m2: 160.0
  min_route_m: 5.0
  max_route_m: 25.0
  dedup_distance_m: 1.0
  max_invalid_depth_fraction: 0.02
  generator: template
  vlm: {base_url: 'http://127.0.0.1:8001/v1', model: Qwen/Qwen3.8-27B, api_key_env: OPENAI_API_KEY, timeout_s: 120.0,
    max_retries: 3, requests_per_minute: 60.0, prompts: prompts/instructions.yaml}
  max_revisions: 2
  compass_views: 8
  rewrite: null
  sampling: decision
  stride: 6
  turn_min_actions: 2
  termination_window: 3
  random_samples_per_episode: 4
eval: {success_distance_m: 3.0, max_steps: 500, workers: 2, batch: 8, dtw: exact, render_on_demand: true,
  seed: 0, oracle_stop_radius_m: 0.5, forward_max_steps: null, history_cache_frames: 16, fsync: true,
  tracker: none, tracker_project: panovln, metrics_tolerance: 1.0e-06}
robot: {host: 127.0.0.1, port: 8765, token_env: null, max_request_mb: 8.0, max_pixels: 8388608, max_frames_per_call: 32,
  session_history: 100, max_sessions: 32, max_batch: 8, batch_wait_ms: 5.0, decode_reduced: true, server_url: 'http://127.0.0.1:8765',
  request_timeout_s: 10.0, max_calls: 200, trial_timeout_s: 600.0, jpeg_quality: 90, send_width: 960,
  asynchronous: false, async_min_tail: 1, setting: null, camera: '0', camera_width: 1920, camera_height: 960,
  camera_frame_timeout_s: 2.0, network_interface: eth0, dds_domain: 0, sdk_timeout_s: 10.0, stop_timeout_s: 0.2,
  kp: 3.0, kd: 0.5, max_vx: 1.0, max_vyaw: 1.2, position_tolerance_m: 0.1, yaw_tolerance_rad: 0.1, control_hz: 20.0,
  odom_stale_s: 0.3, step_timeout_s: 5.0, sim_forward_speed: 0.5, sim_turn_rate: 1.0, sim_network_delay_s: 0.0}
replay: {markers: 4, erp_height: 240, video_erp_height: 480, fps: 8.0, inset_fraction: 0.42, map_px_per_m: 20.0,
  video: false, dpi: 120, data_source: null, train_size: null, turn_bin_deg: 15.0, turn_min_deg: 30.0,
  attention_layers: all}
geometry_pretrain: {out: runs/panovggt-tiny-depth, steps: 3000, batch: 16, lr: 0.001, weight_decay: 0.05,
  warmup_ratio: 0.05, max_grad_norm: 1.0, si_weight: 0.5, train_samples_per_house: 48, val_samples_per_house: 32,
  train_houses: null, val_houses: null, val_bench: null, render_height: null, augment: true, seed: 0,
  save_every: 500, log_every: 25, eval_batch: 32}

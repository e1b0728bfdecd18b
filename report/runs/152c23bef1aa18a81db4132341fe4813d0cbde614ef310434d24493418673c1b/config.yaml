data:
  annotation_mode: "per_frame"
  annotation_ratio: 0.01
  annotation_seed: 0
  dataset: "results/data/synth-cpu"
  fg_point_cap: 4000
  frame_stride: 4
  future_sweeps: 20
  ground:
    candidate_max_z: -1.0
    crop: false
    distance: 0.4
    fit_x_range: [-32.0,32.0]
    fit_y_range: [-32.0,32.0]
    fit_z_range: [-3.0,2.0]
    iterations: 2000
    max_angle_deg: 10.0
    method: "ransac"
    refit: 3
    zone_distance: 0.125
    zone_max_elevation: 0.6
    zone_max_tilt_deg: 30.0
    zone_min_points: 10
    zone_seed: 0.3
  legacy_close_removal: false
  num_frames: 5
  seg_point_cap: 8000
  version: "v1.0-synth"
  voxel_size: [0.25,0.25,0.4]
  x_range: [-16.0,16.0]
  y_range: [-16.0,16.0]
  z_range: [-3.0,2.0]
loss:
  alpha_bg: 0.1
  combination: "paper"
  conf_warmup_epochs: 5
  past_term: true
  penalty:
    alpha: -2.0
    name: "geman_mcclure"
    scale: 1.0
  penalty_warmup_epochs: 0
  phi: 1.0
  preset: "rccd_smooth"
  reweight: true
  smooth_k: 8
  smooth_radius: 0.0
  smooth_weight: 1.0
  theta2: 0.5
method: "weakmotion_fb"
model:
  name: "weakmotionnet"
  width: 0.5
profile: "cpu"
runtime:
  cache_dir: "results/cache"
  device: "auto"
  log_level: "info"
  reuse_presegnet: true
  runs_dir: "results/runs"
  threads: 1
seed: 2
train:
  batch_size: 4
  beta1: 1.0
  beta2: 1.0
  epochs: 30
  gamma: 0.5
  lr: 0.001
  milestones: [15,22,27]
  precision: "bf16"
  presegnet_bn_train_mode: false
  samples_per_epoch: 128
  stage1_batch_size: 16
  stage1_epochs: 8
  stage1_samples_per_epoch: 320

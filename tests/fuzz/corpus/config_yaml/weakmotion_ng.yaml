# resolved config of /work/main/experiments/tiny/weakmotion_ng.yaml (sorted keys, defaults filled in)
data:
  annotation_mode: "one_frame_per_sequence"
  annotation_ratio: 0.001
  annotation_seed: 0
  dataset: "results/data/synth-tiny"
  fg_point_cap: 1000
  frame_stride: 4
  future_sweeps: 20
  legacy_close_removal: false
  num_frames: 5
  seg_point_cap: 2000
  version: "v1.0-synth"
  voxel_size: [0.25,0.25,0.4]
  x_range: [-8.0,8.0]
  y_range: [-8.0,8.0]
  z_range: [-3.0,2.0]
loss:
  alpha_bg: 0.005
  conf_warmup_epochs: 1
  phi: 0.005
  preset: "rccd_smooth"
method: "weakmotion_ng"
model:
  name: "weakmotionnet"
  width: 0.25
profile: "tiny"
seed: 0
train:
  batch_size: 2
  beta1: 1.0
  beta2: 5.0
  epochs: 2
  gamma: 0.5
  lr: 0.001
  milestones: [1]
  samples_per_epoch: 0
# runtime-only, not part of the run id:
runtime:
  cache_dir: "results/cache"
  log_level: "info"
  runs_dir: "results/runs"
  threads: 0
# not read by method weakmotion_ng, not part of the run id: train.stage1_epochs train.stage1_batch_size train.stage1_samples_per_epoch train.presegnet_bn_train_mode

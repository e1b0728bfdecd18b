# Seconds per job: tests and smoke runs only (a 64 x 64 grid, quarter-width network, two epochs).
base: cpu.yaml
profile: tiny
data:
  dataset: results/data/synth-tiny
  x_range: [-8.0, 8.0]
  y_range: [-8.0, 8.0]
  fg_point_cap: 1000
  seg_point_cap: 2000
model:
  width: 0.25
train:
  epochs: 2
  batch_size: 2
  lr: 0.001
  milestones: [1]
  stage1_epochs: 1
  stage1_batch_size: 4
  samples_per_epoch: 0
  stage1_samples_per_epoch: 0
loss:
  conf_warmup_epochs: 1
  penalty_warmup_epochs: 0   # two epochs: the configured penalty from the start (the cpu recipe's L1 start would take both)

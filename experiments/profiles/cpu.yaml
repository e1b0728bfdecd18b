# The synthetic default scaled to 2 CPU cores: a 128 x 128 grid (32 m x 32 m at 0.25 m cells), half-width
# network, short schedule. The training issue sizes these so that one job takes <= 10 min here.
base: paper.yaml
profile: cpu
data:
  dataset: results/data/synth-cpu
  version: v1.0-synth
  x_range: [-16.0, 16.0]
  y_range: [-16.0, 16.0]
  fg_point_cap: 4000
  seg_point_cap: 8000
model:
  width: 0.5
train:
  epochs: 30
  batch_size: 4
  lr: 0.001
  milestones: [15, 22, 27]
  stage1_epochs: 10
  stage1_batch_size: 16
loss:
  conf_warmup_epochs: 5

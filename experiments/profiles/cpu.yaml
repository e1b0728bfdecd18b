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
  epochs: 12
  batch_size: 8
  milestones: [6, 9]

# The synthetic default scaled to 2 CPU cores: a 128 x 128 grid (32 m x 32 m at 0.25 m cells), half-width
# network, short schedule. The training issue sizes these so that one job takes <= 10 min here.
base: paper.yaml
profile: cpu
data:
  dataset: results/data/synth-cpu96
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
  stage1_epochs: 8
  stage1_batch_size: 16
  # The synthetic cpu dataset has 390 training samples (26 scenes); each epoch draws a fresh 128 of them
  # (PreSegNet: 320 of the 1248 labelled keyframes), so a job costs what 30 epochs of 128 samples cost
  # while seeing 3x more scenes. PreSegNet's validation score peaks by epoch 3-5 here.
  samples_per_epoch: 128
  stage1_samples_per_epoch: 320
loss:
  conf_warmup_epochs: 5
  # The benchmark's recipe (issue 42, chosen on val: sweeps/cpu/recipe.yaml, docs/findings.md "The recipe"):
  # the first 2 epochs on the L1 penalty before the configured one. At the zero-motion start the bounded
  # penalties (WL, GM, RCCD) give almost no gradient to metre-long residuals, and this schedule is about 350
  # times shorter than the paper's; from zero motion NG and SelfMotion-NG stayed there in 1 of 3 seeds, with
  # the L1 start in none. A deviation from the paper: every report names it in its header.
  penalty_warmup_epochs: 2

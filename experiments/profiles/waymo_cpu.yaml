# The cpu profile on a synthetic Waymo-format world (`motionlab data synth --format waymo --profile cpu
# --out results/data/waymo-cpu96`: the cpu world's 96 scenes seen by a 64-beam TOP at 10 Hz; 9 samples a
# scene, 234 train / 90 val / 540 test): a 128 x 128 grid over [-16, 16]^2 x [-1, 4] m, the Waymo frame
# rates and evaluation bounds, the cpu schedule. The Waymo table (sweeps/cpu/table_waymo.yaml) runs on it.
base: cpu.yaml
profile: waymo_cpu
data:
  format: waymo
  dataset: results/data/waymo-cpu96
  z_range: [-1.0, 4.0]
  frame_stride: 2
  future_sweeps: 10
  ground:
    candidate_max_z: 0.8
    fit_z_range: [-1.2, 3.2]
train:
  # 234 train samples: each epoch draws 128 of them, as the cpu profile does from its 390.
  samples_per_epoch: 128
eval:
  static_threshold: 0.02
  fast_to: 40.0

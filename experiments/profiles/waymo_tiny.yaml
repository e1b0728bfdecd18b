# The tiny profile on a synthetic Waymo-format world (`motionlab data synth --format waymo --profile tiny`):
# the Waymo pipeline end to end in seconds, for tests and smoke runs.
base: tiny.yaml
profile: waymo_tiny
data:
  format: waymo
  dataset: results/data/waymo-tiny
  z_range: [-1.0, 4.0]
  frame_stride: 2
  future_sweeps: 10
  ground:
    candidate_max_z: 0.8
    fit_z_range: [-1.2, 3.2]
# The evaluation bounds of the Waymo protocol: static is at most 0.2 m over 10 frames (0.02 m; the public
# evaluation script reaches the nuScenes 0.01 instead, UNCERTAIN which produced the paper's table), fast
# is [5, 40) m/s.
eval:
  static_threshold: 0.02
  fast_to: 40.0

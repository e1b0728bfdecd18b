# The paper's Waymo settings (spec/WAYMO.md sections 5-6): v1 segments at 10 Hz, the grid [-32, 32]^2 x
# [-1, 4] m at 0.25 x 0.25 x 0.4 (256 x 256 x 13; the road is at z = 0 in the vehicle frame), 5 input
# frames 0.2 s apart, motion GT over 10 frames (1 s). For GPU users with the Waymo Open Dataset v1
# (training/ and validation/ folders of segment-*.tfrecord).
base: paper.yaml
profile: waymo
data:
  format: waymo
  dataset: data/waymo
  z_range: [-1.0, 4.0]
  frame_stride: 2
  future_sweeps: 10
  # NG's ground segmentation in the vehicle frame (road at z = 0). The paper gives only the 0.4 m inlier
  # distance; the candidate height is UNCERTAIN: the nuScenes rule (z < -1 m in a sensor frame 1.84 m up)
  # is 0.8 m above the road, so 0.8 m here (docs/reference.md, "Waymo").
  ground:
    candidate_max_z: 0.8
    fit_z_range: [-1.2, 3.2]
# The evaluation bounds of the Waymo protocol: static is at most 0.2 m over 10 frames (0.02 m; the public
# evaluation script reaches the nuScenes 0.01 instead, UNCERTAIN which produced the paper's table), fast
# is [5, 40) m/s.
eval:
  static_threshold: 0.02
  fast_to: 40.0

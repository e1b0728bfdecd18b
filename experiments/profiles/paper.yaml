# The paper's nuScenes settings (REFERENCE-FACTS sections 2 and 8): 256 x 256 x 13 grid, 5 frames at
# 0.2 s, Adam 5e-4 halved at epochs 10/20/30/40. For GPU users with real nuScenes.
profile: paper
data:
  dataset: data/nuscenes
  version: v1.0-trainval
  x_range: [-32.0, 32.0]
  y_range: [-32.0, 32.0]
  z_range: [-3.0, 2.0]
  voxel_size: [0.25, 0.25, 0.4]
  num_frames: 5
  frame_stride: 4
  future_sweeps: 20
  fg_point_cap: 12000
  seg_point_cap: 30000
model:
  width: 1.0
train:
  epochs: 80
  batch_size: 16
  lr: 0.0005
  milestones: [10, 20, 30, 40]
  gamma: 0.5

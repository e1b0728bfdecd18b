# selfmotion_ng on the paper's Waymo settings: phi_g 0.005, batch 8 (spec/WAYMO.md section 6).
base: [../profiles/waymo.yaml, ../methods/selfmotion_ng.yaml]
loss: {phi: 0.005}
train: {batch_size: 8}

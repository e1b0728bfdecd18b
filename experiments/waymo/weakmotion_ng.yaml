# weakmotion_ng on the paper's Waymo settings: 0.01 % of one frame per 10-frame sequence (0.001 % in all),
# phi_g 0.005, alpha_BG 0.005, batch 8 (spec/WAYMO.md section 6).
base: [../profiles/waymo.yaml, ../methods/weakmotion_ng.yaml]
data: {annotation_ratio: 0.0001}
train: {batch_size: 8}

# weakmotion_fb on the paper's Waymo settings: phi_bg 0.02, alpha_BG 0.02, batch 12 (the paper's Waymo
# values, spec/WAYMO.md section 6; the public code hard-codes 0.005 for both on both datasets).
base: [../profiles/waymo.yaml, ../methods/weakmotion_fb.yaml]
loss: {phi: 0.02, alpha_bg: 0.02}
train: {batch_size: 12}

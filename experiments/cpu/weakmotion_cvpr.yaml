# The CVPR'23 WeakMotion (1 % labels): PreSegNet masks and the public CCD loss, loss weights 1 and 1.
# alpha_bg and phi_bg are dataset-level weights (the paper uses 0.005 on nuScenes, 0.02 on Waymo). On the
# synthetic cpu data at 30 short epochs, 0.005 left the FG/BG head biased to FG (BG accuracy 72 %) and the
# background moving; probes of FB (100 %): (alpha, phi) = (0.005, 0.005) static/slow/fast 0.284/1.172/5.209,
# BG 72 %; (0.02, 0.02) 0.241/1.020/5.643, BG 79 %; (0.05, 0.2) 0.105/0.637/4.761, BG 87 %; (0.1, 1.0)
# 0.026/0.659/6.494, BG 98 %; (0.1, 0.2) 0.058/1.340/7.762, BG 96 %. One seed each: the differences in the
# motion errors are within the seed noise (noise_floor.yaml); (0.1, 1.0) has the calibrated head and the
# still background. phi stays at the public code's 0.005 here: the CCD combination weights the BG term by
# the BG cell count (97 % of the non-empty cells) and the FG term by the FG cell count, so its BG weight is
# already ~30x that of the FB sum; with phi 1.0 the cpu run collapsed to zero motion (static 0.000, slow
# and fast equal to the zero predictor's, 2ef43064bb3e).
base: ../profiles/cpu.yaml
method: weakmotion_cvpr
model: {name: weakmotionnet}
loss: {preset: ccd_cvpr, phi: 0.005, alpha_bg: 0.1}
train: {beta1: 1.0, beta2: 1.0}
data: {annotation_ratio: 0.01, annotation_mode: per_frame}

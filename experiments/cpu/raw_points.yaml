# Raw points: every point of the three keyframes supervises motion (Tables 7 and 9).
# alpha_bg and phi_bg are dataset-level weights (the paper uses 0.005 on nuScenes, 0.02 on Waymo). On the
# synthetic cpu data at 30 short epochs, 0.005 left the FG/BG head biased to FG (BG accuracy 72 %) and the
# background moving; probes of FB (100 %): (alpha, phi) = (0.005, 0.005) static/slow/fast 0.284/1.172/5.209,
# BG 72 %; (0.02, 0.02) 0.241/1.020/5.643, BG 79 %; (0.05, 0.2) 0.105/0.637/4.761, BG 87 %; (0.1, 1.0)
# 0.026/0.659/6.494, BG 98 %. (0.1, 0.2) keeps the head calibrated without damping the fast motion.
# With this profile's alpha_bg 0.1 and 4,000-point cap, raw points' head is 99 % right on the background and
# hides their ego-following field, so their static error is below FB (100 %)'s; with the paper's 0.005 and
# 12,000 (sweeps/cpu/static_fb100_vs_raw_paper_weights.yaml) it is 2.5-5x FB's in every seed, as in Table 7.
base: ../profiles/cpu.yaml
method: raw_points
model: {name: weakmotionnet}
# phi (the BG static weight) does not act on raw points (no point is BG to them); it is FB's 1.0 so that this
# config and the methods sweep (built on weakmotion_fb.yaml) name the same run.
loss: {preset: rccd_smooth, phi: 1.0, alpha_bg: 0.1}
data: {annotation_ratio: 0.01, annotation_mode: per_frame}

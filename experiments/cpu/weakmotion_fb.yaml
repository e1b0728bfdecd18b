# WeakMotion-FB (1 % labels per frame): PreSegNet FG masks supervise RCCD + smoothness; FG/BG head.
# alpha_bg and phi_bg are dataset-level weights (the paper uses 0.005 on nuScenes, 0.02 on Waymo). On the
# synthetic cpu data at 30 short epochs, 0.005 left the FG/BG head biased to FG (BG accuracy 72 %) and the
# background moving; probes of FB (100 %): (alpha, phi) = (0.005, 0.005) static/slow/fast 0.284/1.172/5.209,
# BG 72 %; (0.02, 0.02) 0.241/1.020/5.643, BG 79 %; (0.05, 0.2) 0.105/0.637/4.761, BG 87 %; (0.1, 1.0)
# 0.026/0.659/6.494, BG 98 %; (0.1, 0.2) 0.058/1.340/7.762, BG 96 %; on the 40-scene data, (0.3, 1.0)
# 0.0401/1.488/3.258, BG 98.2 %, FG 72 % against (0.1, 1.0) 0.0327/1.499/3.351, BG 97.8 %, FG 87.7 %. One seed each: the differences in the
# motion errors are within the seed noise (noise_floor.yaml); (0.1, 1.0) has the calibrated head and the
# still background. A larger phi trades the slow
# motion for the static error: (0.1, 3.0) static 0.0163, slow 2.241 (-28 % against zero motion, under the
# 30 % the issue asks), fast 5.397, BG 96.6 % (seed 0).
base: ../profiles/cpu.yaml
method: weakmotion_fb
model: {name: weakmotionnet}
loss: {preset: rccd_smooth, phi: 1.0, alpha_bg: 0.1}
data: {annotation_ratio: 0.01, annotation_mode: per_frame}

# WeakMotion-NG (0.1 % of one frame per 10-frame sequence): RANSAC non-ground points supervise motion.
# alpha_bg / phi_bg are the cpu profile's recalibrated dataset weights (the paper's nuScenes 0.005 left the
# FG/BG head biased to FG on this data): the probes and why are in docs/old-data/findings-40-scenes.md ("Class weights").
base: ../profiles/cpu.yaml
method: weakmotion_ng
model: {name: weakmotionnet}
loss: {preset: rccd_smooth, phi: 0.005, alpha_bg: 0.1}
data: {annotation_ratio: 0.001, annotation_mode: one_frame_per_sequence}

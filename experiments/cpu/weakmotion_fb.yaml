# WeakMotion-FB (1 % labels per frame): PreSegNet FG masks supervise RCCD + smoothness; FG/BG head.
# alpha_bg / phi_bg are the cpu profile's recalibrated dataset weights (the paper's nuScenes 0.005 left the
# FG/BG head biased to FG on this data): the probes and why are in docs/old-data/findings-40-scenes.md ("Class weights").
base: ../profiles/cpu.yaml
method: weakmotion_fb
model: {name: weakmotionnet}
loss: {preset: rccd_smooth, phi: 1.0, alpha_bg: 0.1}
data: {annotation_ratio: 0.01, annotation_mode: per_frame}

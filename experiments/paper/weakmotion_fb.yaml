# WeakMotion-FB (1 % labels per frame): PreSegNet FG masks supervise RCCD + smoothness; FG/BG head.
base: ../profiles/paper.yaml
method: weakmotion_fb
model: {name: weakmotionnet}
loss: {preset: rccd_smooth, phi: 0.005, alpha_bg: 0.005}
data: {annotation_ratio: 0.01, annotation_mode: per_frame}

# WeakMotion-FB (1 % labels per frame): PreSegNet FG masks supervise RCCD + smoothness; FG/BG head.
# The method's facts at the paper's settings; a profile's experiments/<profile>/weakmotion_fb.yaml names this
# file after the profile and holds only what that profile changes.
method: weakmotion_fb
model: {name: weakmotionnet}
loss: {preset: rccd_smooth, phi: 0.005, alpha_bg: 0.005}
data: {annotation_ratio: 0.01, annotation_mode: per_frame}

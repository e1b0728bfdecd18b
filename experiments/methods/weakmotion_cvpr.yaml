# The CVPR'23 WeakMotion (1 % labels): PreSegNet masks and the public CCD loss, loss weights 1 and 1.
method: weakmotion_cvpr
model: {name: weakmotionnet}
loss: {preset: ccd_cvpr, phi: 0.005, alpha_bg: 0.005}
train: {beta1: 1.0, beta2: 1.0}
data: {annotation_ratio: 0.01, annotation_mode: per_frame}

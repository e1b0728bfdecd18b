# WeakMotion-NG (0.1 % of one frame per 10-frame sequence): RANSAC non-ground points supervise motion.
method: weakmotion_ng
model: {name: weakmotionnet}
loss: {preset: rccd_smooth, phi: 0.005, alpha_bg: 0.005}
data: {annotation_ratio: 0.001, annotation_mode: one_frame_per_sequence}

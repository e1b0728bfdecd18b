# Raw points: every point of the three keyframes supervises motion (Tables 7 and 9).
method: raw_points
model: {name: weakmotionnet}
loss: {preset: rccd_smooth, phi: 0.005, alpha_bg: 0.005}
data: {annotation_ratio: 0.01, annotation_mode: per_frame}

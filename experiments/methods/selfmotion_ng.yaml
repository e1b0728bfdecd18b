# SelfMotion-NG (no labels): non-ground points, ground gets the static loss with phi_g = 0.02.
method: selfmotion_ng
model: {name: selfmotionnet}
loss: {preset: rccd_smooth, phi: 0.02}

# Shared settings of the chain used by the config tests.
method: selfmotion_ng
train:
  epochs: 40
  batch_size: 8
data:
  annotation_ratio: 0.01
loss:
  preset: rccd_smooth
  phi: 0.02

base: common.yaml
profile: cpu
train:
  epochs: 12
model:
  width: 0.5

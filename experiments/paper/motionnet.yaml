# Fully supervised MotionNet (experiments/methods/motionnet.yaml) with its public single-sequence schedule:
# Adam 0.002, batch 8, halved at epochs 10/20/30/40, 45 epochs.
base: [../profiles/paper.yaml, ../methods/motionnet.yaml]
train:
  epochs: 45
  batch_size: 8
  lr: 0.002

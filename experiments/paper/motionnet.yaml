# Fully supervised MotionNet (Table 1's upper bound), its public single-sequence schedule: Adam 0.002,
# batch 8, halved at epochs 10/20/30/40, 45 epochs. GT motion, cell category and motion state from the boxes.
base: ../profiles/paper.yaml
method: motionnet
model: {name: motionnet}
data: {annotation_ratio: 1.0}
train:
  epochs: 45
  batch_size: 8
  lr: 0.002

# Fully supervised MotionNet: GT motion, cell category and motion state from the boxes.
base: ../profiles/tiny.yaml
method: motionnet
model: {name: motionnet}
data: {annotation_ratio: 1.0}

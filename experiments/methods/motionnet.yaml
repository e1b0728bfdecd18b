# Fully supervised MotionNet (Table 1's upper bound): GT motion, cell category and motion state from the
# boxes; L = L_disp + L_cls + L_state.
method: motionnet
model: {name: motionnet}
data: {annotation_ratio: 1.0}

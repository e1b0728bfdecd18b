# Fully supervised MotionNet on the cpu profile's schedule (the budget every cpu method gets): GT motion,
# cell category and motion state from the boxes; L = L_disp + L_cls + L_state.
base: ../profiles/cpu.yaml
method: motionnet
model: {name: motionnet}
data: {annotation_ratio: 1.0}

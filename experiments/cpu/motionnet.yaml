# Fully supervised MotionNet (experiments/methods/motionnet.yaml) on the cpu profile's schedule (the budget
# every cpu method gets).
base: [../profiles/cpu.yaml, ../methods/motionnet.yaml]

# motionnet on the tiny profile (experiments/methods/motionnet.yaml).
base: [../profiles/tiny.yaml, ../methods/motionnet.yaml]

# motionnet on the paper's Waymo settings (experiments/methods/motionnet.yaml).
base: [../profiles/waymo.yaml, ../methods/motionnet.yaml]

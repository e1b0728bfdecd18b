# motionnet on the waymo_cpu profile (experiments/methods/motionnet.yaml).
base: [../profiles/waymo_cpu.yaml, ../methods/motionnet.yaml]

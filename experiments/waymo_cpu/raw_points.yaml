# raw_points on the waymo_cpu profile (experiments/methods/raw_points.yaml).
base: [../profiles/waymo_cpu.yaml, ../methods/raw_points.yaml]

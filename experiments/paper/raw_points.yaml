# raw_points on the paper profile (experiments/methods/raw_points.yaml).
base: [../profiles/paper.yaml, ../methods/raw_points.yaml]

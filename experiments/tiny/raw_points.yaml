# raw_points on the tiny profile (experiments/methods/raw_points.yaml).
base: [../profiles/tiny.yaml, ../methods/raw_points.yaml]

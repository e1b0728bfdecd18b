# raw_points on the paper's Waymo settings (experiments/methods/raw_points.yaml).
base: [../profiles/waymo.yaml, ../methods/raw_points.yaml]

# raw_points on the waymo_tiny profile (experiments/methods/raw_points.yaml): the Waymo pipeline in seconds.
base: [../profiles/waymo_tiny.yaml, ../methods/raw_points.yaml]

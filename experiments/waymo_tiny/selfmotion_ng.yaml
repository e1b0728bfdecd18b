# selfmotion_ng on the waymo_tiny profile (experiments/methods/selfmotion_ng.yaml): the Waymo pipeline in seconds.
base: [../profiles/waymo_tiny.yaml, ../methods/selfmotion_ng.yaml]

# weakmotion_ng on the waymo_tiny profile (experiments/methods/weakmotion_ng.yaml): the Waymo pipeline in seconds.
base: [../profiles/waymo_tiny.yaml, ../methods/weakmotion_ng.yaml]

# weakmotion_cvpr on the waymo_tiny profile (experiments/methods/weakmotion_cvpr.yaml): the Waymo pipeline in seconds.
base: [../profiles/waymo_tiny.yaml, ../methods/weakmotion_cvpr.yaml]

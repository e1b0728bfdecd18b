# weakmotion_fb on the waymo_tiny profile (experiments/methods/weakmotion_fb.yaml): the Waymo pipeline in seconds.
base: [../profiles/waymo_tiny.yaml, ../methods/weakmotion_fb.yaml]

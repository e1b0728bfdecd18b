# motionnet on the waymo_tiny profile (experiments/methods/motionnet.yaml): the Waymo pipeline in seconds.
base: [../profiles/waymo_tiny.yaml, ../methods/motionnet.yaml]

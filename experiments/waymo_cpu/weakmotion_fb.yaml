# weakmotion_fb on the waymo_cpu profile (experiments/methods/weakmotion_fb.yaml).
base: [../profiles/waymo_cpu.yaml, ../methods/weakmotion_fb.yaml]

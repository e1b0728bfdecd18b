# weakmotion_cvpr on the waymo_cpu profile (experiments/methods/weakmotion_cvpr.yaml).
base: [../profiles/waymo_cpu.yaml, ../methods/weakmotion_cvpr.yaml]

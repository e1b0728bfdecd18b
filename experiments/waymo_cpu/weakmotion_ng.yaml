# weakmotion_ng on the waymo_cpu profile (experiments/methods/weakmotion_ng.yaml).
base: [../profiles/waymo_cpu.yaml, ../methods/weakmotion_ng.yaml]

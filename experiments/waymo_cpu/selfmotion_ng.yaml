# selfmotion_ng on the waymo_cpu profile (experiments/methods/selfmotion_ng.yaml).
base: [../profiles/waymo_cpu.yaml, ../methods/selfmotion_ng.yaml]

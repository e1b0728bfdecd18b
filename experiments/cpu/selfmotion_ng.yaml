# selfmotion_ng on the cpu profile (experiments/methods/selfmotion_ng.yaml).
base: [../profiles/cpu.yaml, ../methods/selfmotion_ng.yaml]

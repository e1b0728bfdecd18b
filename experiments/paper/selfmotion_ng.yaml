# selfmotion_ng on the paper profile (experiments/methods/selfmotion_ng.yaml).
base: [../profiles/paper.yaml, ../methods/selfmotion_ng.yaml]

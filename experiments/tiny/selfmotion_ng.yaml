# selfmotion_ng on the tiny profile (experiments/methods/selfmotion_ng.yaml).
base: [../profiles/tiny.yaml, ../methods/selfmotion_ng.yaml]

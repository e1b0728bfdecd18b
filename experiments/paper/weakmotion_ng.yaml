# weakmotion_ng on the paper profile (experiments/methods/weakmotion_ng.yaml).
base: [../profiles/paper.yaml, ../methods/weakmotion_ng.yaml]

# weakmotion_ng on the tiny profile (experiments/methods/weakmotion_ng.yaml).
base: [../profiles/tiny.yaml, ../methods/weakmotion_ng.yaml]

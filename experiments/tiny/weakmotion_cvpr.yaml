# weakmotion_cvpr on the tiny profile (experiments/methods/weakmotion_cvpr.yaml).
base: [../profiles/tiny.yaml, ../methods/weakmotion_cvpr.yaml]

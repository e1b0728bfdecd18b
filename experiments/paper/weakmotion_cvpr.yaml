# weakmotion_cvpr on the paper profile (experiments/methods/weakmotion_cvpr.yaml).
base: [../profiles/paper.yaml, ../methods/weakmotion_cvpr.yaml]

# weakmotion_cvpr on the paper's Waymo settings (experiments/methods/weakmotion_cvpr.yaml).
base: [../profiles/waymo.yaml, ../methods/weakmotion_cvpr.yaml]

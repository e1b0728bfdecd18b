# weakmotion_fb on the paper profile (experiments/methods/weakmotion_fb.yaml).
base: [../profiles/paper.yaml, ../methods/weakmotion_fb.yaml]

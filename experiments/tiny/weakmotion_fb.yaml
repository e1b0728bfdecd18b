# weakmotion_fb on the tiny profile (experiments/methods/weakmotion_fb.yaml).
base: [../profiles/tiny.yaml, ../methods/weakmotion_fb.yaml]

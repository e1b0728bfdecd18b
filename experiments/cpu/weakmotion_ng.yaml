# WeakMotion-NG (experiments/methods/weakmotion_ng.yaml) on the cpu profile.
# alpha_bg / phi_bg are the cpu profile's recalibrated dataset weights (the paper's nuScenes 0.005 left the
# FG/BG head biased to FG on this data): the probes and why are in docs/old-data/findings-40-scenes.md ("Class weights").
base: [../profiles/cpu.yaml, ../methods/weakmotion_ng.yaml]
loss: {alpha_bg: 0.1}

# The CVPR'23 WeakMotion (experiments/methods/weakmotion_cvpr.yaml) on the cpu profile.
# alpha_bg / phi_bg are the cpu profile's recalibrated dataset weights (the paper's nuScenes 0.005 left the
# FG/BG head biased to FG on this data): the probes and why are in docs/old-data/findings-40-scenes.md ("Class weights").
# phi stays at the public code's 0.005: the CCD combination already weights the BG term by the BG cell
# count, and phi 1.0 collapsed the cpu run to zero motion (docs/old-data/findings-40-scenes.md).
base: [../profiles/cpu.yaml, ../methods/weakmotion_cvpr.yaml]
loss: {alpha_bg: 0.1}

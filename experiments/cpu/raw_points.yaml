# Raw points (experiments/methods/raw_points.yaml) on the cpu profile.
# alpha_bg / phi_bg are the cpu profile's recalibrated dataset weights (the paper's nuScenes 0.005 left the
# FG/BG head biased to FG on this data): the probes and why are in docs/old-data/findings-40-scenes.md ("Class weights").
# With these weights raw points' head hides their ego-following field; with the paper's (alpha_bg 0.005,
# fg_point_cap 12000) their static error is 2.5-5x FB (100 %)'s, as in Table 7 (docs/old-data/findings-40-scenes.md).
# phi (the BG static weight) does not act on raw points (no point is BG to them); it is FB's 1.0 so that this
# config and the methods sweep (built on weakmotion_fb.yaml) name the same run.
base: [../profiles/cpu.yaml, ../methods/raw_points.yaml]
loss: {phi: 1.0, alpha_bg: 0.1}

# Issue 6's static-error comparison with the two settings it turns on at the paper's values: the FG/BG class
# weight alpha_bg 0.005 (the cpu profile's 0.1) and the 12,000-point cap of the motion loss (the profile's
# 4,000). Under the protocol a method's static error is the share of static cells its FG/BG head calls FG
# times its motion there. The paper's raw points have an FG-biased head (BG 84 %, FG 97 %, Table 7) over a
# field that follows the ego motion (static 1.721 without a head, Table 9); the cpu profile's alpha_bg makes
# the head 99 % right on the background and hides that field, and its cap hands raw points a third of their
# points (11.4-15.7k in the crop) where the paper's keeps about half of a nuScenes keyframe's.
# FB keeps the profile's phi_bg 1.0; the last row (one seed) is FB with the paper's phi_bg 0.005 as well.
name: static_fb100_vs_raw_paper_weights_cpu
title: "WeakMotion-FB (100 %) against raw points with the paper's alpha_bg and point cap: static error, three seeds (cpu profile)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  loss.alpha_bg: 0.005
  data.fg_point_cap: 12000
axes:
  - variants:
      - {label: "WeakMotion-FB (100 %)", set: {data.annotation_ratio: 1.0}, reference: {static: 0.0224, slow: 0.2366, fast: 1.1974, bg_acc: 0.937, fg_acc: 0.951, overall_acc: 0.938}}
      - {label: "raw points (1 %)", set: {method: raw_points}, reference: {static: 0.086, slow: 0.502, fast: 6.093, bg_acc: 0.84, fg_acc: 0.97, overall_acc: 0.85}}
      - {label: "WeakMotion-FB (100 %), phi_bg 0.005", set: {data.annotation_ratio: 1.0, loss.phi: 0.005, seed: 0}, reference: {static: 0.0224, slow: 0.2366, fast: 1.1974, bg_acc: 0.937, fg_acc: 0.951, overall_acc: 0.938}}
seeds: [0, 1, 2]
report:
  baseline: "WeakMotion-FB (100 %)"
  columns: [static.mean, static_bg, static_bg_near_moving, static_fg, oracle_fgbg.static, no_zeroing.static, slow.mean, fast.mean, bg_acc, fg_acc]

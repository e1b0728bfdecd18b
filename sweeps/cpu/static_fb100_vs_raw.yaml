# Issue 6's static-error comparison with three seeds: WeakMotion-FB with GT masks (100 %) against raw points
# (1 %, the same FG/BG head and weights). metrics.json's static_sources splits each static mean into its
# background-category and object-category (parked) cells, and the background cells within 1 m (4 cells)
# of a moving object.
name: static_fb100_vs_raw_cpu
title: "WeakMotion-FB (100 %) against raw points: static error, three seeds (cpu profile)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
axes:
  - variants:
      - {label: "WeakMotion-FB (100 %)", set: {data.annotation_ratio: 1.0}, reference: {static: 0.0224, slow: 0.2366, fast: 1.1974, bg_acc: 0.937, fg_acc: 0.951, overall_acc: 0.938}}
      - {label: "raw points (1 %)", set: {method: raw_points}, reference: {static: 0.086, slow: 0.502, fast: 6.093, bg_acc: 0.84, fg_acc: 0.97, overall_acc: 0.85}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, static_bg, static_bg_near_moving, static_fg, oracle_fgbg.static, no_zeroing.static, slow.mean, fast.mean, bg_acc, fg_acc]

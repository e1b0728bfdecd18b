# Issue 6: the static comparison of static_fb100_vs_raw.yaml at a 3.25x longer schedule (every training sample
# each epoch); each job takes ~21 min here, twice the cpu budget. 3 seeds: FB (100 %) 0.0209 +- 0.0023, raw
# points 0.0203 +- 0.0146 (0.0271 / 0.0035 / 0.0303: above FB where raw learns motion, below where it does not).
name: static_fb100_vs_raw_long_cpu
title: "WeakMotion-FB (100 %) against raw points at all 416 training samples per epoch (3.25x the cpu schedule; ~21 min a job)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  train.samples_per_epoch: 0
axes:
  - variants:
      - {label: "WeakMotion-FB (100 %)", set: {data.annotation_ratio: 1.0}, reference: {static: 0.0224, slow: 0.2366, fast: 1.1974, bg_acc: 0.937, fg_acc: 0.951, overall_acc: 0.938}}
      - {label: "raw points (1 %)", set: {method: raw_points}, reference: {static: 0.086, slow: 0.502, fast: 6.093, bg_acc: 0.84, fg_acc: 0.97, overall_acc: 0.85}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, static_bg, static_bg_near_moving, static_fg, oracle_fgbg.static, no_zeroing.static, slow.mean, fast.mean, bg_acc, fg_acc]

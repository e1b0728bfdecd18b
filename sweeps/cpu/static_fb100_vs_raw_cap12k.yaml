# Issue 6's static-error comparison of static_fb100_vs_raw.yaml with the paper's point cap (12,000 per frame
# for the motion loss, spec section 8) instead of the cpu profile's 4,000. The cpu profile scaled the cap
# with the grid's area; on its data that keeps the FG sets whole in 92 % of the frames and the non-ground sets
# in 85 %, but the raw sets (11.4-15.7k points in the crop) at 30 %: raw points saw a third of their
# supervision where the paper's cap keeps about half of a nuScenes keyframe's. With 12,000 every set is
# nearly whole.
name: static_fb100_vs_raw_cap12k_cpu
title: "WeakMotion-FB (100 %) against raw points with the paper's 12,000-point cap: static error, three seeds (cpu profile)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  data.fg_point_cap: 12000
axes:
  - variants:
      - {label: "WeakMotion-FB (100 %)", set: {data.annotation_ratio: 1.0}, reference: {static: 0.0224, slow: 0.2366, fast: 1.1974, bg_acc: 0.937, fg_acc: 0.951, overall_acc: 0.938}}
      - {label: "raw points (1 %)", set: {method: raw_points}, reference: {static: 0.086, slow: 0.502, fast: 6.093, bg_acc: 0.84, fg_acc: 0.97, overall_acc: 0.85}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, static_bg, static_bg_near_moving, static_fg, oracle_fgbg.static, no_zeroing.static, slow.mean, fast.mean, bg_acc, fg_acc]

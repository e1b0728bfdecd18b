# Do raw points learn no motion here because of where training starts? Table 7's raw points (1 %) stay at
# zero motion in all 3 seeds (slow 3.13-3.35, fast 10.2-11.4), and their smoothness term falls to 0.001 by
# epoch 2 and stays there (a locally constant field), as Table 6 (h)'s does until it leaves zero motion
# (sweeps/cpu/smooth_start.yaml). The paper's raw points move (slow 0.502) and put a field on the static
# world (Table 9). Test: raw points with their first 2 epochs on the L1 penalty (`loss.penalty_warmup_epochs`),
# beside Table 7's raw points and FB rows at 1 % (the same run ids: done there).
name: raw_start_cpu
title: "Raw points from zero motion: Table 7's 1 % rows, plain and with 2 L1 epochs first (cpu profile, bf16)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  train.precision: bf16
  data.annotation_ratio: 0.01
  data.annotation_mode: per_frame
axes:
  - variants:
      - {label: "raw points (1 %)", set: {method: raw_points}, reference: {static: 0.086, slow: 0.502, fast: 6.093, bg_acc: 0.84, fg_acc: 0.97, overall_acc: 0.85}}
      - {label: "raw points (1 %), 2 L1 epochs first", set: {method: raw_points, loss.penalty_warmup_epochs: 2}}
      - {label: "predicted FG points, WeakMotion-FB (1 %)", set: {method: weakmotion_fb}, reference: {static: 0.023, slow: 0.239, fast: 1.211, bg_acc: 0.96, fg_acc: 0.92, overall_acc: 0.95}}
seeds: [0, 1, 2]
report:
  calibration: [zero_motion]
  baseline: "raw points (1 %)"
  columns: [static.mean, static_bg_near_moving, oracle_fgbg.static, no_zeroing.static, slow.mean, fast.mean, bg_acc, fg_acc]
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "an L1 start makes raw points move", from: "raw points (1 %)", to: "raw points (1 %), 2 L1 epochs first", metrics: [slow.mean, fast.mean], expect: lower}
    - {claim: "FB beats raw points started with L1", from: "raw points (1 %), 2 L1 epochs first", to: "predicted FG points, WeakMotion-FB (1 %)", metrics: [static.mean, slow.mean, fast.mean], expect: lower}

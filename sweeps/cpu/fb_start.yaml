# Is FB (0.01 %)'s collapsed seed the zero-motion start (docs/old-data/findings-40-scenes.md, Table 7 at 0.01 %)? Table 7's FB
# (0.01 %) seed 1 ends at zero motion (0.0011 m per 0.5 s on the test cells) with the static term at 0.001, the
# GM start the gm_start runs cure with 2 L1 epochs first. Test: FB (0.01 %) with `loss.penalty_warmup_epochs: 2`,
# beside Table 7's FB and raw points rows at 0.01 % (the same run ids: done there).
# Result (docs/old-data/findings-40-scenes.md, Table 7 section): no; seed 1 falls to zero motion within the L1 epochs too (its
# PreSegNet calls 5.9 % of the background FG), seeds 0 and 2 end where they were.
name: fb_start_cpu
title: "FB at 0.01 % from zero motion: Table 7's rows, plain and with 2 L1 epochs first (cpu profile, bf16)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  train.precision: bf16
  data.annotation_ratio: 0.001
  data.annotation_mode: one_frame_per_sequence
axes:
  - variants:
      - {label: "raw points (0.01 %)", set: {method: raw_points}, reference: {static: 0.126, slow: 0.496, fast: 6.363, bg_acc: 0.83, fg_acc: 0.87, overall_acc: 0.83}}
      - {label: "predicted FG points, WeakMotion-FB (0.01 %)", set: {method: weakmotion_fb}, reference: {static: 0.046, slow: 0.261, fast: 1.81, bg_acc: 0.95, fg_acc: 0.78, overall_acc: 0.94}}
      - {label: "WeakMotion-FB (0.01 %), 2 L1 epochs first", set: {method: weakmotion_fb, loss.penalty_warmup_epochs: 2}}
seeds: [0, 1, 2]
report:
  calibration: [zero_motion]
  baseline: "raw points (0.01 %)"
  columns: [static.mean, static_bg_near_moving, no_zeroing.static, slow.mean, fast.mean, bg_acc, fg_acc]
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "an L1 start keeps FB (0.01 %) off zero motion", from: "predicted FG points, WeakMotion-FB (0.01 %)", to: "WeakMotion-FB (0.01 %), 2 L1 epochs first", metrics: [slow.mean, fast.mean], expect: lower}
    - {claim: "FB started with L1 beats raw points at 0.01 %", from: "raw points (0.01 %)", to: "WeakMotion-FB (0.01 %), 2 L1 epochs first", metrics: [static.mean, slow.mean, fast.mean], expect: lower}

# Table 7's two reversed claims at 1 % (docs/old-data/findings-40-scenes.md): with the cpu profile's FG/BG class weight
# (alpha_bg 0.1) and point cap (4,000) raw points learn next to no motion and their head is 98.8 % right on
# the background, so it hides the field that raw points put on the static world (no zeroing: static 0.48-2.93
# against FB's 0.05-0.06). The same two rows with the paper's alpha_bg 0.005 and 12,000-point cap, as
# sweeps/cpu/static_fb100_vs_raw_paper_weights.yaml did for FB at 100 % on the earlier data. FB keeps the
# profile's phi_bg 1.0.
name: table7_paper_weights_cpu
title: "Table 7 at 1 % with the paper's alpha_bg 0.005 and 12,000-point cap: raw points against WeakMotion-FB (cpu profile, bf16)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  train.precision: bf16
  loss.alpha_bg: 0.005
  data.fg_point_cap: 12000
  data.annotation_ratio: 0.01
  data.annotation_mode: per_frame
axes:
  - variants:
      - {label: "raw points (1 %)", set: {method: raw_points}, reference: {static: 0.086, slow: 0.502, fast: 6.093, bg_acc: 0.84, fg_acc: 0.97, overall_acc: 0.85}}
      - {label: "predicted FG points, WeakMotion-FB (1 %)", set: {method: weakmotion_fb}, reference: {static: 0.023, slow: 0.239, fast: 1.211, bg_acc: 0.96, fg_acc: 0.92, overall_acc: 0.95}}
seeds: [0, 1, 2]
report:
  calibration: [zero_motion]
  baseline: "raw points (1 %)"
  columns: [static.mean, static_bg_near_moving, oracle_fgbg.static, no_zeroing.static, slow.mean, fast.mean, bg_acc, fg_acc]
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "FB beats raw points at 1 %, the paper's weights", from: "raw points (1 %)", to: "predicted FG points, WeakMotion-FB (1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB's head is more accurate on BG than raw points', the paper's weights", from: "raw points (1 %)", to: "predicted FG points, WeakMotion-FB (1 %)", metric: bg_acc}

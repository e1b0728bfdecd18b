# Why does the smoothness term make Table 6's (h) worse than (g) here (docs/old-data/findings-40-scenes.md)? In (h)'s train.jsonl
# the smoothness term stays at 0.001-0.004 for 10-25 epochs while the future Chamfer term stays at 0.4-0.5: the
# field is locally constant (next to zero motion), and (g)'s seeds leave that plateau by epoch 7. The L1
# smoothness gradient does not fade with the residual, GM's does (0.16 at 2 m, 0.015 at 5 m), so from zero
# motion smoothness holds a moving object's points to their static neighbours. Test: (g) and (h) with their
# first 2 epochs on the L1 penalty (`loss.penalty_warmup_epochs`, as in sweeps/cpu/gm_start.yaml), beside
# Table 6's own (g) and (h) (the same run ids: done there).
name: smooth_start_cpu
title: "Smoothness from zero motion: Table 6 (g) and (h), plain and with 2 L1 epochs first (cpu profile, 1 % masks, bf16)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  model.name: selfmotionnet
  train.precision: bf16
axes:
  - variants:
      - {label: "(g) RCCD", set: {loss.preset: rccd}, reference: {static: 0.060, slow: 0.396, fast: 1.574}}
      - {label: "(h) RCCD + smooth", set: {loss.preset: rccd_smooth}, reference: {static: 0.039, slow: 0.236, fast: 1.134}}
      - {label: "(g) RCCD, 2 L1 epochs first", set: {loss.preset: rccd, loss.penalty_warmup_epochs: 2}}
      - {label: "(h) RCCD + smooth, 2 L1 epochs first", set: {loss.preset: rccd_smooth, loss.penalty_warmup_epochs: 2}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "(g) RCCD"
  calibration: [zero_motion]
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "smoothness lowers every group (as Table 6)", from: "(g) RCCD", to: "(h) RCCD + smooth", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "an L1 start lowers (h)'s moving errors", from: "(h) RCCD + smooth", to: "(h) RCCD + smooth, 2 L1 epochs first", metrics: [slow.mean, fast.mean], expect: lower}
    - {claim: "with an L1 start, smoothness lowers every group", from: "(g) RCCD, 2 L1 epochs first", to: "(h) RCCD + smooth, 2 L1 epochs first", metrics: [static.mean, slow.mean, fast.mean], expect: lower}

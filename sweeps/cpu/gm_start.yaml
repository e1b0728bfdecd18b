# Why do the redescending penalties stay at zero motion in some seeds (docs/old-data/findings-40-scenes.md)? Geman-McClure's
# gradient 2e / (e^2 + 1)^2 is 0.16 at 2 m and 0.015 at 5 m, and from zero motion the residuals of moving
# points are metres long. Test: the same GM training with its first 2 epochs on the L1 penalty (Table 6 (b),
# whose gradient does not fade), in the demo probe's setting (FB supervision at 100 % masks, no head, no
# PreSegNet, 8 epochs; its L2 and GM seeds 0-2 are the same runs), 6 seeds each, with L2 (row a) beside.
name: gm_start_cpu
title: "Geman-McClure from zero motion: plain against 2 L1 epochs first, and L2 (cpu profile, 8 epochs, 6 seeds)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  model.name: selfmotionnet
  data.annotation_ratio: 1.0
  train.epochs: 8
  train.milestones: [6, 7]
  loss.conf_warmup_epochs: 2
  loss.preset: chamfer_gm
axes:
  - variants:
      - {label: "(a) Chamfer-L2", set: {loss.preset: chamfer_l2}, reference: {static: 0.524, slow: 0.824, fast: 2.274}}
      - {label: "(d) Chamfer-GM", set: {}, reference: {static: 0.077, slow: 0.406, fast: 1.662}}
      - {label: "(d) Chamfer-GM, 2 L1 epochs first", set: {loss.penalty_warmup_epochs: 2}}
seeds: [0, 1, 2, 3, 4, 5]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "(a) Chamfer-L2"
  calibration: [zero_motion]
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "an L1 start lowers GM's moving errors", from: "(d) Chamfer-GM", to: "(d) Chamfer-GM, 2 L1 epochs first", metrics: [slow.mean, fast.mean], expect: lower}
    - {claim: "GM beats L2", from: "(a) Chamfer-L2", to: "(d) Chamfer-GM", metrics: [static.mean, slow.mean, fast.mean]}
    # The paper's (a) -> (d) change, against GM with the L1 start:
    - {claim: "GM with an L1 start beats L2", from: "(a) Chamfer-L2", to: "(d) Chamfer-GM, 2 L1 epochs first", metric: static.mean, paper: {from: 0.524, to: 0.077}}
    - {claim: "GM with an L1 start beats L2", from: "(a) Chamfer-L2", to: "(d) Chamfer-GM, 2 L1 epochs first", metric: slow.mean, paper: {from: 0.824, to: 0.406}}
    - {claim: "GM with an L1 start beats L2", from: "(a) Chamfer-L2", to: "(d) Chamfer-GM, 2 L1 epochs first", metric: fast.mean, paper: {from: 2.274, to: 1.662}}

# Table 1's reversed "FB beats the CVPR loss on static" (docs/old-data/findings-40-scenes.md, Table 1 section): with one head FB's
# field beats the CVPR loss's (head swap, -30 % in every seed), and the CVPR runs' heads call more of the
# background BG (99.5 % against 97.5 % at 1 %). Their settings differ in the loss weights too: the CVPR runs keep
# the public code's beta1 = beta2 = 1, FB the paper's beta2 = 5 (the motion loss five times the head's
# cross-entropy on the shared backbone). Test: FB (1 %) with beta2 = 1, beside Table 1's CVPR and FB rows at
# 1 % (the same run ids for seeds 0-2), with seeds 3 and 4 added to both (their slow claim read p 0.051 at 3).
name: table1_weights_cpu
title: "FB against the CVPR loss at 1 % with the CVPR's loss weights (cpu profile, bf16, 5 seeds)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  train.precision: bf16
  data.annotation_ratio: 0.01
axes:
  - variants:
      - {label: "WeakMotion-FB (1 %), beta2 1", set: {train.beta2: 1.0}}
      - {label: "WeakMotion [CVPR] (1 %)", set: {method: weakmotion_cvpr, loss.preset: ccd_cvpr, loss.phi: 0.005, train.beta2: 1.0}, reference: {static: 0.0558, slow: 0.4337, fast: 1.7823}}
      - {label: "WeakMotion-FB (1 %)", set: {}, reference: {static: 0.0231, slow: 0.2390, fast: 1.2108}}
seeds: [0, 1, 2, 3, 4]
report:
  calibration: [zero_motion]
  baseline: "WeakMotion [CVPR] (1 %)"
  columns: [static.mean, static_bg_near_moving, no_zeroing.static, slow.mean, fast.mean, bg_acc, fg_acc]
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "FB beats the CVPR loss at 1 % (5 seeds)", from: "WeakMotion [CVPR] (1 %)", to: "WeakMotion-FB (1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB's loss beats the CVPR loss at the same loss weights", from: "WeakMotion [CVPR] (1 %)", to: "WeakMotion-FB (1 %), beta2 1", metrics: [static.mean, slow.mean, fast.mean], expect: lower}
    - {claim: "beta2 1 gives FB's head the CVPR runs' care on BG", from: "WeakMotion-FB (1 %)", to: "WeakMotion-FB (1 %), beta2 1", metric: bg_acc, expect: higher}

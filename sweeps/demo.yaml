# The demo sweep (`motionlab demo`, scripts/run.sh): Table 6's baseline (a) Chamfer-L2 against the paper's loss
# (h) RCCD + smoothness on the cpu benchmark's recipe (the profile's L1 start), 3 seeds of 8 epochs, on a
# 36-scene demo world of the cpu benchmark's generator (`motionlab data synth --profile cpu --scenes 36`: train
# 23 / val 4 / test 9 scenes; `motionlab demo` generates it at the path below when it is missing). WeakMotion-FB
# supervision without the segmentation head, as the paper's rows (a)-(h); the demo uses the full FG masks
# (100 %) so that no PreSegNet stage is needed (sweeps/cpu96/table6.yaml is the 1 % table with every row).
# 9 minutes on 2 cores after the build (AMD EPYC Zen 5: world 114 s, cache 7 s, 6 runs 419 s at 2 jobs). The first benchmark's demo (40 scenes, the paper's start) is
# docs/old-data/demo.md.
name: demo
title: "Demo: Table 6 rows (a) and (h), cpu benchmark recipe, 36-scene demo world, 8 epochs, 3 seeds"
base: ../experiments/cpu/weakmotion_fb.yaml
overrides:
  data.dataset: results/data/synth-demo36
  model.name: selfmotionnet
  data.annotation_ratio: 1.0
  train.epochs: 8
  train.milestones: [6, 7]
  loss.conf_warmup_epochs: 2
axes:
  - variants:
      - label: "(a) Chamfer-L2 (baseline)"
        set: {loss.preset: chamfer_l2}
        reference: {static: 0.524, slow: 0.824, fast: 2.274}
      - label: "(h) RCCD + smooth"
        set: {loss.preset: rccd_smooth}
        reference: {static: 0.039, slow: 0.236, fast: 1.134}
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "(a) Chamfer-L2 (baseline)"
  split: test
  calibration: [zero_motion]
  claim_kind: demo   # report/paper.md: the paper's own claims, this project's diagnostics, or the demo
  claims:
    - {claim: "RCCD + smooth beats L2", from: "(a) Chamfer-L2 (baseline)", to: "(h) RCCD + smooth", metrics: [static.mean, slow.mean, fast.mean]}
  notes:
    - "Synthetic data at the cpu profile (128 x 128 grid, half-width network, 8 epochs, 3 seeds, a 36-scene world): compare the relative changes with the paper's, not the absolute errors."
    - "Paper values: Table 6 (nuScenes, WeakMotion-FB with 1 % masks, 80 epochs)."

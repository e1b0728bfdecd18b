# The demo sweep (`motionlab demo`): Table 6 rows (a), (d), (g), (h) of the paper on the synthetic `cpu`
# dataset, shortened to fit the 15-minute demo on 2 cores (8 runs of about 71 s). WeakMotion-FB supervision without the
# segmentation head, as the paper's rows (a)-(h); the demo uses the full FG masks (100 %) so that no
# PreSegNet stage is needed (sweeps/cpu/table6.yaml is the 1 % version with every row).
name: demo
title: "Demo: RCCD ablation (Table 6 rows a, d, g, h), synthetic cpu profile, 6 epochs, 2 seeds"
base: ../experiments/cpu/weakmotion_fb.yaml
overrides:
  model.name: selfmotionnet
  data.annotation_ratio: 1.0
  train.epochs: 6
  train.milestones: [4, 5]
  loss.conf_warmup_epochs: 2
axes:
  - variants:
      - label: "(a) Chamfer-L2 (baseline)"
        set: {loss.preset: chamfer_l2}
        reference: {static: 0.524, slow: 0.824, fast: 2.274}
      - label: "(d) Chamfer-GM"
        set: {loss.preset: chamfer_gm}
        reference: {static: 0.077, slow: 0.406, fast: 1.662}
      - label: "(g) RCCD"
        set: {loss.preset: rccd}
        reference: {static: 0.060, slow: 0.396, fast: 1.574}
      - label: "(h) RCCD + smooth"
        set: {loss.preset: rccd_smooth}
        reference: {static: 0.039, slow: 0.236, fast: 1.134}
seeds: [0, 1]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "(a) Chamfer-L2 (baseline)"
  split: test
  notes:
    - "Synthetic data at the cpu profile (128 x 128 grid, half-width network, 6 epochs, 2 seeds): compare the relative changes with the paper's, not the absolute errors."
    - "Paper values: Table 6 (nuScenes, WeakMotion-FB with 1 % masks, 80 epochs)."
  calibration: [zero_motion]
  claims:
    - {claim: "GM beats L2", from: "(a) Chamfer-L2 (baseline)", to: "(d) Chamfer-GM", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "RCCD + smooth beats L2", from: "(a) Chamfer-L2 (baseline)", to: "(h) RCCD + smooth", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "smoothness lowers every group", from: "(g) RCCD", to: "(h) RCCD + smooth", metrics: [static.mean, slow.mean, fast.mean]}

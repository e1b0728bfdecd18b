# Which of the paper's claims show within the demo's budget? The demo's setting (FB supervision at 100 %
# masks, no segmentation head, no PreSegNet) at 8 epochs, 3 seeds: Table 6 rows (a), (d), (h) and Table 9's
# raw points against SelfMotion-NG (both without a head). Its report chose the demo's rows (docs/old-data/findings-40-scenes.md).
name: demo_probe_cpu
title: "Demo probe: Table 6 (a, d, h) and Table 9 rows at 8 epochs (cpu profile, 3 seeds)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  model.name: selfmotionnet
  data.annotation_ratio: 1.0
  train.epochs: 8
  train.milestones: [6, 7]
  loss.conf_warmup_epochs: 2
axes:
  - variants:
      - {label: "(a) Chamfer-L2 (baseline)", set: {loss.preset: chamfer_l2}, reference: {static: 0.524, slow: 0.824, fast: 2.274}}
      - {label: "(d) Chamfer-GM", set: {loss.preset: chamfer_gm}, reference: {static: 0.077, slow: 0.406, fast: 1.662}}
      - {label: "(h) RCCD + smooth", set: {loss.preset: rccd_smooth}, reference: {static: 0.039, slow: 0.236, fast: 1.134}}
      - {label: "Table 9: raw points", set: {method: raw_points}, reference: {static: 1.721, slow: 0.529, fast: 6.123}}
      - {label: "Table 9: SelfMotion-NG", set: {method: selfmotion_ng, loss.phi: 0.02}, reference: {static: 0.044, slow: 0.266, fast: 2.184}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "(a) Chamfer-L2 (baseline)"
  calibration: [zero_motion]
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "GM beats L2", from: "(a) Chamfer-L2 (baseline)", to: "(d) Chamfer-GM", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "RCCD + smooth beats L2", from: "(a) Chamfer-L2 (baseline)", to: "(h) RCCD + smooth", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "non-ground points beat raw points", from: "Table 9: raw points", to: "Table 9: SelfMotion-NG", metrics: [static.mean, slow.mean, fast.mean]}

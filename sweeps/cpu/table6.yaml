# Table 6 of the paper: the RCCD ablation (WeakMotion-FB, 1 % masks). Rows (a)-(h) are trained without
# the segmentation head (selfmotionnet), row (i) with it. Profile: cpu.
name: table6_cpu
title: "Table 6: RCCD ablation (WeakMotion-FB, 1 % masks, cpu profile)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  model.name: selfmotionnet
axes:
  - variants:
      - {label: "(a) Chamfer-L2 (baseline)", set: {loss.preset: chamfer_l2}, reference: {static: 0.524, slow: 0.824, fast: 2.274}}
      - {label: "(b) Chamfer-L1", set: {loss.preset: chamfer_l1}, reference: {static: 0.205, slow: 0.429, fast: 1.775}}
      - {label: "(c) Chamfer-WL", set: {loss.preset: chamfer_wl}, reference: {static: 0.087, slow: 0.444, fast: 1.741}}
      - {label: "(d) Chamfer-GM", set: {loss.preset: chamfer_gm}, reference: {static: 0.077, slow: 0.406, fast: 1.662}}
      - {label: "(e) Multi-frame Chamfer-GM", set: {loss.preset: multiframe_gm}, reference: {static: 0.083, slow: 0.413, fast: 1.464}}
      - {label: "(f) CCD-L1 (the CVPR loss)", set: {loss.preset: ccd_l1}, reference: {static: 0.103, slow: 0.389, fast: 1.571}}
      - {label: "(g) RCCD", set: {loss.preset: rccd}, reference: {static: 0.060, slow: 0.396, fast: 1.574}}
      - {label: "(h) RCCD + smooth", set: {loss.preset: rccd_smooth}, reference: {static: 0.039, slow: 0.236, fast: 1.134}}
      - {label: "(i) RCCD + smooth + seg", set: {loss.preset: rccd_smooth, model.name: weakmotionnet}, reference: {static: 0.023, slow: 0.239, fast: 1.211}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "(a) Chamfer-L2 (baseline)"

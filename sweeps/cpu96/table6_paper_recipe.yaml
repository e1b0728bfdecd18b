# Table 6 on the paper's recipe (issue 42: both on record): sweeps/cpu96/table6.yaml without the cpu profile's
# L1 start, so that every row trains from zero motion on its own penalty as in the paper. Its claims are the
# paper's Table 6 claims, filed as diagnostics (report/paper.md counts the paper's claims once, on the benchmark's
# recipe); set beside table6_cpu96 they show what the L1 start changes in each verdict.
name: table6_paper_recipe_cpu96
title: "Table 6 on the paper's recipe: RCCD ablation from zero motion (WeakMotion-FB, 1 % masks, cpu benchmark, fp32)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start: no L1 epochs first (the cpu profile's recipe has 2)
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
  calibration: [zero_motion]   # the floor: the same cells scored for a prediction of no motion
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "(a) Chamfer-L2 (baseline)"
  # The comparisons the paper draws from Table 6 (report/paper.md): the paper's change comes from the rows'
  # references, this benchmark's from the store.
  claim_kind: diagnostic   # the paper's claims on the paper's recipe: on record beside table6_cpu96, not counted twice
  claims:
    - {claim: "L1 beats L2", from: "(a) Chamfer-L2 (baseline)", to: "(b) Chamfer-L1", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "WL beats L2", from: "(a) Chamfer-L2 (baseline)", to: "(c) Chamfer-WL", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "GM beats L2", from: "(a) Chamfer-L2 (baseline)", to: "(d) Chamfer-GM", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "GM beats L1 on static", from: "(b) Chamfer-L1", to: "(d) Chamfer-GM", metric: static.mean}
    - {claim: "GM beats WL on static", from: "(c) Chamfer-WL", to: "(d) Chamfer-GM", metric: static.mean}
    - {claim: "the past frame lowers fast", from: "(d) Chamfer-GM", to: "(e) Multi-frame Chamfer-GM", metric: fast.mean}
    - {claim: "consistency reweighting lowers static", from: "(e) Multi-frame Chamfer-GM", to: "(g) RCCD", metric: static.mean}
    - {claim: "RCCD beats the CVPR loss on static", from: "(f) CCD-L1 (the CVPR loss)", to: "(g) RCCD", metric: static.mean}
    - {claim: "smoothness lowers every group", from: "(g) RCCD", to: "(h) RCCD + smooth", metrics: [static.mean, slow.mean, fast.mean]}
    # As the paper states it: "(h) ... decreases the prediction errors of the three groups by 62 %, 39 % and 27 % compared to (f)".
    - {claim: "RCCD + smooth beats the CVPR loss", from: "(f) CCD-L1 (the CVPR loss)", to: "(h) RCCD + smooth", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "the FG/BG head lowers static", from: "(h) RCCD + smooth", to: "(i) RCCD + smooth + seg", metric: static.mean}

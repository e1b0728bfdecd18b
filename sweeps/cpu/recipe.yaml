# The benchmark's recipe, chosen on val (issue 42): which change keeps every method the paper trains off
# zero motion at every seed? On the earlier world 33 of 146 runs never left it (raw points 17 of 18, plain GM
# 4 of 6, Table 6's WL and GM 1 of 3 each, NG 3 of 12, SelfMotion-NG 3 of 15): at the zero-motion start the
# bounded penalties give almost no gradient to metre-long residuals. Rows: the methods that collapsed, and
# FB (1 %) to see that the change costs the others nothing, each on the paper's recipe and with the first 2
# epochs on Table 6 (b)'s L1 penalty (`loss.penalty_warmup_epochs: 2`). Read on val: `report.split: val`.
name: recipe_cpu
title: "The recipe, on val: the paper's against 2 L1 epochs first (cpu profile, fp32, 3 seeds)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
axes:
  - variants:
      - {label: "WeakMotion-FB (1 %)", set: {}}
      - {label: "WeakMotion-NG (0.01 %)", set: {method: weakmotion_ng, loss.phi: 0.005, data.annotation_ratio: 0.001, data.annotation_mode: one_frame_per_sequence}}
      - {label: "SelfMotion-NG", set: {method: selfmotion_ng, model.name: selfmotionnet, loss.phi: 0.02}}
      - {label: "raw points (1 %)", set: {method: raw_points}}
      - {label: "(c) Chamfer-WL", set: {model.name: selfmotionnet, loss.preset: chamfer_wl}}
      - {label: "(d) Chamfer-GM", set: {model.name: selfmotionnet, loss.preset: chamfer_gm}}
  - variants:
      - {label: "paper", set: {}}
      - {label: "L1 start", set: {loss.penalty_warmup_epochs: 2}}
seeds: [0, 1, 2]
report:
  split: val
  columns: [static.mean, slow.mean, fast.mean]
  calibration: [zero_motion]
  claim_kind: diagnostic
  claims:
    - {claim: "the L1 start lowers FB's moving errors", from: "WeakMotion-FB (1 %) / paper", to: "WeakMotion-FB (1 %) / L1 start", metrics: [slow.mean, fast.mean], expect: lower}
    - {claim: "the L1 start lowers NG's moving errors", from: "WeakMotion-NG (0.01 %) / paper", to: "WeakMotion-NG (0.01 %) / L1 start", metrics: [slow.mean, fast.mean], expect: lower}
    - {claim: "the L1 start lowers SelfMotion-NG's moving errors", from: "SelfMotion-NG / paper", to: "SelfMotion-NG / L1 start", metrics: [slow.mean, fast.mean], expect: lower}
    - {claim: "the L1 start lowers raw points' moving errors", from: "raw points (1 %) / paper", to: "raw points (1 %) / L1 start", metrics: [slow.mean, fast.mean], expect: lower}
    - {claim: "the L1 start lowers WL's moving errors", from: "(c) Chamfer-WL / paper", to: "(c) Chamfer-WL / L1 start", metrics: [slow.mean, fast.mean], expect: lower}
    - {claim: "the L1 start lowers GM's moving errors", from: "(d) Chamfer-GM / paper", to: "(d) Chamfer-GM / L1 start", metrics: [slow.mean, fast.mean], expect: lower}

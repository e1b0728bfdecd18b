# Table 7 of the paper: the weak supervision source (raw points, non-ground points, predicted FG points)
# at 1 % per frame and at 0.01 % (0.1 % of one frame per 10). Profile: cpu.
name: table7_cpu
title: "Table 7: weak supervision source (cpu profile)"
base: ../../experiments/cpu/weakmotion_fb.yaml
axes:
  - variants:
      - {label: "raw points", set: {method: raw_points}, reference: {}}
      - {label: "non-ground points (WeakMotion-NG)", set: {method: weakmotion_ng, loss.phi: 0.005}, reference: {}}
      - {label: "predicted FG points (WeakMotion-FB)", set: {method: weakmotion_fb}, reference: {}}
  - zip: {data.annotation_ratio: [0.01, 0.001], data.annotation_mode: [per_frame, one_frame_per_sequence]}
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean, bg_acc, fg_acc, overall_acc]
  notes:
    - "Paper, 1 %: raw 0.086 / 0.502 / 6.093, 84 / 97 / 85 %; NG 0.022 / 0.249 / 1.533, 93 / 94 / 93 %; FB 0.023 / 0.239 / 1.211, 96 / 92 / 95 %."
    - "Paper, 0.01 %: raw 0.126 / 0.496 / 6.363, 83 / 87 / 83 %; NG 0.037 / 0.247 / 1.642, 96 / 76 / 94 %; FB 0.046 / 0.261 / 1.810, 95 / 78 / 94 %."

# Table 7 of the paper: the weak supervision source (raw points, non-ground points, predicted FG points)
# at 1 % per frame and at 0.01 % (0.1 % of one frame per 10). Profile: cpu.
name: table7_cpu
title: "Table 7: weak supervision source (cpu profile, bf16; Table 8: PreSegNet's own accuracy)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  train.precision: bf16   # shares the NG (0.01 %) and FB (1 %) runs of sweeps/cpu/table1.yaml
# Rows: each source at 1 % of every keyframe and at 0.01 % (0.1 % of one keyframe per 10); the paper's
# numbers as references (Table 8's PreSegNet accuracy on the FB rows).
axes:
  - variants:
      - {label: "raw points (1 %)", set: {method: raw_points, data.annotation_ratio: 0.01, data.annotation_mode: per_frame}, reference: {static: 0.086, slow: 0.502, fast: 6.093, bg_acc: 0.84, fg_acc: 0.97, overall_acc: 0.85}}
      - {label: "non-ground points, WeakMotion-NG (1 %)", set: {method: weakmotion_ng, loss.phi: 0.005, data.annotation_ratio: 0.01, data.annotation_mode: per_frame}, reference: {static: 0.022, slow: 0.249, fast: 1.533, bg_acc: 0.93, fg_acc: 0.94, overall_acc: 0.93}}
      - {label: "predicted FG points, WeakMotion-FB (1 %)", set: {method: weakmotion_fb, data.annotation_ratio: 0.01, data.annotation_mode: per_frame}, reference: {static: 0.023, slow: 0.239, fast: 1.211, bg_acc: 0.96, fg_acc: 0.92, overall_acc: 0.95, presegnet.bg_acc: 0.898, presegnet.fg_acc: 0.941, presegnet.overall_acc: 0.9}}
      - {label: "raw points (0.01 %)", set: {method: raw_points, data.annotation_ratio: 0.001, data.annotation_mode: one_frame_per_sequence}, reference: {static: 0.126, slow: 0.496, fast: 6.363, bg_acc: 0.83, fg_acc: 0.87, overall_acc: 0.83}}
      - {label: "non-ground points, WeakMotion-NG (0.01 %)", set: {method: weakmotion_ng, loss.phi: 0.005, data.annotation_ratio: 0.001, data.annotation_mode: one_frame_per_sequence}, reference: {static: 0.037, slow: 0.247, fast: 1.642, bg_acc: 0.96, fg_acc: 0.76, overall_acc: 0.94}}
      - {label: "predicted FG points, WeakMotion-FB (0.01 %)", set: {method: weakmotion_fb, data.annotation_ratio: 0.001, data.annotation_mode: one_frame_per_sequence}, reference: {static: 0.046, slow: 0.261, fast: 1.81, bg_acc: 0.95, fg_acc: 0.78, overall_acc: 0.94, presegnet.bg_acc: 0.856, presegnet.fg_acc: 0.795, presegnet.overall_acc: 0.853}}
seeds: [0, 1, 2]
report:
  calibration: [zero_motion]   # the floor: the same cells scored for a prediction of no motion
  columns: [static.mean, slow.mean, fast.mean, bg_acc, fg_acc, overall_acc, presegnet.bg_acc, presegnet.fg_acc, presegnet.overall_acc]
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "NG beats raw points at 1 %", from: "raw points (1 %)", to: "non-ground points, WeakMotion-NG (1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats raw points at 1 %", from: "raw points (1 %)", to: "predicted FG points, WeakMotion-FB (1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB's head is more accurate on BG than raw points' at 1 %", from: "raw points (1 %)", to: "predicted FG points, WeakMotion-FB (1 %)", metric: bg_acc}
    - {claim: "NG beats raw points at 0.01 %", from: "raw points (0.01 %)", to: "non-ground points, WeakMotion-NG (0.01 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats raw points at 0.01 %", from: "raw points (0.01 %)", to: "predicted FG points, WeakMotion-FB (0.01 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB's head is more accurate on BG than raw points' at 0.01 %", from: "raw points (0.01 %)", to: "predicted FG points, WeakMotion-FB (0.01 %)", metric: bg_acc}
    - {claim: "FB against NG at 1 %", from: "non-ground points, WeakMotion-NG (1 %)", to: "predicted FG points, WeakMotion-FB (1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB against NG at 0.01 %", from: "non-ground points, WeakMotion-NG (0.01 %)", to: "predicted FG points, WeakMotion-FB (0.01 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "Table 8: PreSegNet is more accurate with 1 % than with 0.01 %", from: "predicted FG points, WeakMotion-FB (0.01 %)", to: "predicted FG points, WeakMotion-FB (1 %)", metrics: [presegnet.bg_acc, presegnet.fg_acc, presegnet.overall_acc]}

# Table 9 of the paper: self-supervision source (raw points vs non-ground points). Profile: cpu.
name: table9_cpu
title: "Table 9: self-supervision source (cpu profile)"
base: ../../experiments/cpu/selfmotion_ng.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
axes:
  - variants:
      - {label: "raw points", set: {method: raw_points}, reference: {static: 1.721, slow: 0.529, fast: 6.123}}
      - {label: "SelfMotion-NG (non-ground points)", set: {method: selfmotion_ng}, reference: {static: 0.044, slow: 0.266, fast: 2.184}}
seeds: [0, 1, 2]
report:
  calibration: [zero_motion]   # the floor: the same cells scored for a prediction of no motion
  columns: [static.mean, oracle_fgbg.static, slow.mean, fast.mean]
  baseline: "raw points"
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "non-ground points beat raw points", from: "raw points", to: "SelfMotion-NG (non-ground points)", metrics: [static.mean, slow.mean, fast.mean]}

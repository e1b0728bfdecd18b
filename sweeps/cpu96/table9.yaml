# Table 9 of the paper: self-supervision source (raw points vs non-ground points). Profile: cpu.
# On the cpu benchmark (issue 42): the 96-scene world of the cpu profile (results/data/synth-cpu96; train 26 /
# val 10 / test 60 scenes), the profile's recipe (2 L1 epochs first, a deviation each report names), fp32, one
# frozen install and one thread count per table; run with `sweep run --until-decided` (docs/findings.md).
name: table9_cpu96
title: "Table 9: self-supervision source (cpu benchmark, L1 start, fp32)"
base: ../../experiments/cpu/selfmotion_ng.yaml
axes:
  - variants:
      - {label: "raw points", set: {method: raw_points}, reference: {static: 1.721, slow: 0.529, fast: 6.123}}
      - {label: "SelfMotion-NG (non-ground points)", set: {method: selfmotion_ng}, reference: {static: 0.044, slow: 0.266, fast: 2.184}}
seeds: [0, 1, 2]
report:
  calibration: [zero_motion]   # the floor: the same cells scored for a prediction of no motion
  columns: [static.mean, oracle_fgbg.static, slow.mean, fast.mean]
  baseline: "raw points"
  claim_kind: paper   # report/paper.md: the paper's own claims, this project's diagnostics, or the demo
  claims:
    - {claim: "non-ground points beat raw points", from: "raw points", to: "SelfMotion-NG (non-ground points)", metrics: [static.mean, slow.mean, fast.mean]}

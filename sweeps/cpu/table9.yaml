# Table 9 of the paper: self-supervision source (raw points vs non-ground points). Profile: cpu.
name: table9_cpu
title: "Table 9: self-supervision source (cpu profile)"
base: ../../experiments/cpu/selfmotion_ng.yaml
axes:
  - variants:
      - {label: "raw points", set: {method: raw_points}, reference: {static: 1.721, slow: 0.529, fast: 6.123}}
      - {label: "SelfMotion-NG (non-ground points)", set: {method: selfmotion_ng}, reference: {static: 0.044, slow: 0.266, fast: 2.184}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, oracle_fgbg.static, slow.mean, fast.mean]
  baseline: "raw points"

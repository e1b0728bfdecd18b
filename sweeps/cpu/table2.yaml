# Tables 2 and 8 of the paper: FG/BG segmentation accuracy of the WeakMotionNet head (test split) for
# WeakMotion-NG and WeakMotion-FB at 0.1 %, 1 %, 100 %. Profile: cpu.
name: table2_cpu
title: "Table 2: FG/BG segmentation of the WeakMotionNet head (cpu profile, bf16)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  train.precision: bf16   # the runs of sweeps/cpu/table1.yaml (the same rows)
axes:
  - variants:
      - {label: "WeakMotion-NG (0.01 %)", set: {method: weakmotion_ng, loss.phi: 0.005, data.annotation_ratio: 0.001, data.annotation_mode: one_frame_per_sequence}, reference: {bg_acc: 0.956, fg_acc: 0.757, overall_acc: 0.944}}
      - {label: "WeakMotion-FB (0.1 %)", set: {data.annotation_ratio: 0.001}, reference: {bg_acc: 0.957, fg_acc: 0.879, overall_acc: 0.952}}
      - {label: "WeakMotion-FB (1.0 %)", set: {data.annotation_ratio: 0.01}, reference: {bg_acc: 0.956, fg_acc: 0.920, overall_acc: 0.954}}
      - {label: "WeakMotion-FB (100 %)", set: {data.annotation_ratio: 1.0}, reference: {bg_acc: 0.937, fg_acc: 0.951, overall_acc: 0.938}}
seeds: [0, 1, 2]
report:
  columns: [bg_acc, fg_acc, overall_acc]
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "FB's head finds more FG than NG's", from: "WeakMotion-NG (0.01 %)", to: "WeakMotion-FB (0.1 %)", metric: fg_acc}
    - {claim: "FG accuracy grows from 0.1 % to 1 %", from: "WeakMotion-FB (0.1 %)", to: "WeakMotion-FB (1.0 %)", metric: fg_acc}
    - {claim: "FG accuracy grows from 1 % to 100 %", from: "WeakMotion-FB (1.0 %)", to: "WeakMotion-FB (100 %)", metric: fg_acc}
    - {claim: "BG accuracy drops from 1 % to 100 %", from: "WeakMotion-FB (1.0 %)", to: "WeakMotion-FB (100 %)", metric: bg_acc}

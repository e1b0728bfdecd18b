# Table 1 of the paper (our methods): WeakMotion-FB / CVPR WeakMotion at 0.1 %, 1 %, 100 % masks,
# WeakMotion-NG (0.1 % of one frame per 10) and SelfMotion-NG. Profile: cpu.
name: table1_cpu
title: "Table 1: weakly and self-supervised methods (cpu profile, bf16)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  train.precision: bf16   # 1.2x a job (docs/old-data/findings-40-scenes.md, "bf16"); tables 1, 2 and 7 share their runs
axes:
  - variants:
      - {label: "SelfMotion-NG (0 %)", set: {method: selfmotion_ng, model.name: selfmotionnet, loss.phi: 0.02}, reference: {static: 0.0439, slow: 0.2656, fast: 2.1838}}
      - {label: "WeakMotion-NG (0.01 %)", set: {method: weakmotion_ng, loss.phi: 0.005, data.annotation_ratio: 0.001, data.annotation_mode: one_frame_per_sequence}, reference: {static: 0.0374, slow: 0.2466, fast: 1.6421}}
      - {label: "WeakMotion [CVPR] (0.1 %)", set: {method: weakmotion_cvpr, loss.preset: ccd_cvpr, loss.phi: 0.005, train.beta2: 1.0, data.annotation_ratio: 0.001}, reference: {static: 0.0426, slow: 0.4009, fast: 2.1342}}
      - {label: "WeakMotion-FB (0.1 %)", set: {data.annotation_ratio: 0.001}, reference: {static: 0.0259, slow: 0.2472, fast: 1.4037}}
      - {label: "WeakMotion [CVPR] (1 %)", set: {method: weakmotion_cvpr, loss.preset: ccd_cvpr, loss.phi: 0.005, train.beta2: 1.0, data.annotation_ratio: 0.01}, reference: {static: 0.0558, slow: 0.4337, fast: 1.7823}}
      - {label: "WeakMotion-FB (1 %)", set: {data.annotation_ratio: 0.01}, reference: {static: 0.0231, slow: 0.2390, fast: 1.2108}}
      - {label: "WeakMotion [CVPR] (100 %)", set: {method: weakmotion_cvpr, loss.preset: ccd_cvpr, loss.phi: 0.005, train.beta2: 1.0, data.annotation_ratio: 1.0}, reference: {static: 0.0243, slow: 0.3316, fast: 1.6422}}
      - {label: "WeakMotion-FB (100 %)", set: {data.annotation_ratio: 1.0}, reference: {static: 0.0224, slow: 0.2366, fast: 1.1974}}
      # The ceiling: fully supervised MotionNet on the same schedule (GT motion, category and state).
      - {label: "MotionNet (full supervision)", set: {method: motionnet, model.name: motionnet, data.annotation_ratio: 1.0}, reference: {static: 0.0201, slow: 0.2292, fast: 0.9454}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, static.median, slow.mean, slow.median, fast.mean, fast.median]
  baseline: "SelfMotion-NG (0 %)"
  calibration: [zero_motion]   # the floor: the same cells scored for a prediction of no motion
  claim_kind: old-data   # the first benchmark (docs/old-data/): on record, apart from the current counts (report/paper.md)
  claims:
    - {claim: "FB beats the CVPR loss at 0.1 %", from: "WeakMotion [CVPR] (0.1 %)", to: "WeakMotion-FB (0.1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats the CVPR loss at 1 %", from: "WeakMotion [CVPR] (1 %)", to: "WeakMotion-FB (1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats the CVPR loss at 100 %", from: "WeakMotion [CVPR] (100 %)", to: "WeakMotion-FB (100 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "NG with 0.01 % beats the CVPR loss with 1 %", from: "WeakMotion [CVPR] (1 %)", to: "WeakMotion-NG (0.01 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "a few labels (NG) beat none (SelfMotion-NG)", from: "SelfMotion-NG (0 %)", to: "WeakMotion-NG (0.01 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats NG", from: "WeakMotion-NG (0.01 %)", to: "WeakMotion-FB (0.1 %)", metrics: [static.mean, fast.mean]}
    - {claim: "FB improves from 0.1 % to 1 %", from: "WeakMotion-FB (0.1 %)", to: "WeakMotion-FB (1 %)", metrics: [fast.mean]}
    - {claim: "full supervision stays ahead of FB (100 %)", from: "WeakMotion-FB (100 %)", to: "MotionNet (full supervision)", metrics: [static.mean, slow.mean, fast.mean]}

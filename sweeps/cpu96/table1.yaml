# Table 1 of the paper (our methods): WeakMotion-FB / CVPR WeakMotion at 0.1 %, 1 %, 100 % masks,
# WeakMotion-NG (0.1 % of one frame per 10) and SelfMotion-NG. Profile: cpu.
# On the cpu benchmark (issue 42): the 96-scene world of the cpu profile (results/data/synth-cpu96; train 26 /
# val 10 / test 60 scenes), the profile's recipe (2 L1 epochs first, a deviation each report names), fp32, one
# frozen install and one thread count per table; run with `sweep run --until-decided` (docs/findings.md).
name: table1_cpu96
title: "Table 1: weakly and self-supervised methods (cpu benchmark, L1 start, fp32)"
base: ../../experiments/cpu/weakmotion_fb.yaml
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
  claim_kind: paper   # report/paper.md: the paper's own claims, this project's diagnostics, or the demo
  claims:
    - {claim: "FB beats the CVPR loss at 0.1 %", from: "WeakMotion [CVPR] (0.1 %)", to: "WeakMotion-FB (0.1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats the CVPR loss at 1 %", from: "WeakMotion [CVPR] (1 %)", to: "WeakMotion-FB (1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats the CVPR loss at 100 %", from: "WeakMotion [CVPR] (100 %)", to: "WeakMotion-FB (100 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "NG with 0.01 % beats the CVPR loss with 1 %", from: "WeakMotion [CVPR] (1 %)", to: "WeakMotion-NG (0.01 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "a few labels (NG) beat none (SelfMotion-NG)", from: "SelfMotion-NG (0 %)", to: "WeakMotion-NG (0.01 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats NG", from: "WeakMotion-NG (0.01 %)", to: "WeakMotion-FB (0.1 %)", metrics: [static.mean, fast.mean]}
    - {claim: "FB improves from 0.1 % to 1 %", from: "WeakMotion-FB (0.1 %)", to: "WeakMotion-FB (1 %)", metrics: [fast.mean]}
    - {claim: "full supervision stays ahead of FB (100 %)", from: "WeakMotion-FB (100 %)", to: "MotionNet (full supervision)", metrics: [static.mean, slow.mean, fast.mean]}

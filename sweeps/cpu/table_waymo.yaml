# The paper's Waymo table (tab_waymo, WOD validation; spec/WAYMO.md section 7) on the synthetic Waymo world
# at the cpu size (profile waymo_cpu; `motionlab data synth --format waymo --profile cpu --out
# results/data/waymo-cpu96` first). The rows motionlab implements (the paper's plain SelfMotion is not one),
# with the paper's Waymo values: WeakMotion-FB phi_bg 0.02 and alpha_BG 0.02, NG and SelfMotion-NG phi 0.005;
# WeakMotion-NG with 0.01 % of one frame per 10-frame sequence (0.001 % in all). fp32: the same numbers on
# every CPU kind (docs/reference.md, "Threads").
name: table_waymo_cpu
title: "Table (Waymo): weakly and self-supervised methods on the synthetic Waymo world (waymo_cpu profile, fp32)"
base: ../../experiments/waymo_cpu/weakmotion_fb.yaml
axes:
  - variants:
      - {label: "MotionNet (full supervision)", set: {method: motionnet, model.name: motionnet, data.annotation_ratio: 1.0}, reference: {static: 0.0263, slow: 0.2620, fast: 0.9493}}
      - {label: "SelfMotion-NG (0 %)", set: {method: selfmotion_ng, model.name: selfmotionnet, loss.phi: 0.005}, reference: {static: 0.0418, slow: 0.3394, fast: 1.8110}}
      - {label: "WeakMotion-NG (0.001 %)", set: {method: weakmotion_ng, loss.phi: 0.005, data.annotation_ratio: 0.0001, data.annotation_mode: one_frame_per_sequence}, reference: {static: 0.0402, slow: 0.3178, fast: 1.5540}}
      - {label: "WeakMotion [CVPR] (0.1 %)", set: {method: weakmotion_cvpr, loss.preset: ccd_cvpr, loss.phi: 0.005, train.beta2: 1.0, data.annotation_ratio: 0.001}, reference: {static: 0.0297, slow: 0.3581, fast: 1.6362}}
      - {label: "WeakMotion-FB (0.1 %)", set: {loss.phi: 0.02, loss.alpha_bg: 0.02, data.annotation_ratio: 0.001}, reference: {static: 0.0295, slow: 0.3215, fast: 1.2830}}
      - {label: "WeakMotion [CVPR] (1 %)", set: {method: weakmotion_cvpr, loss.preset: ccd_cvpr, loss.phi: 0.005, train.beta2: 1.0, data.annotation_ratio: 0.01}, reference: {static: 0.0334, slow: 0.3458, fast: 1.5655}}
      - {label: "WeakMotion-FB (1 %)", set: {loss.phi: 0.02, loss.alpha_bg: 0.02, data.annotation_ratio: 0.01}, reference: {static: 0.0291, slow: 0.3046, fast: 1.2136}}
      - {label: "WeakMotion [CVPR] (100 %)", set: {method: weakmotion_cvpr, loss.preset: ccd_cvpr, loss.phi: 0.005, train.beta2: 1.0, data.annotation_ratio: 1.0}, reference: {static: 0.0219, slow: 0.3385, fast: 1.6576}}
      - {label: "WeakMotion-FB (100 %)", set: {loss.phi: 0.02, loss.alpha_bg: 0.02, data.annotation_ratio: 1.0}, reference: {static: 0.0205, slow: 0.2981, fast: 1.2342}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "SelfMotion-NG (0 %)"
  calibration: [zero_motion]
  claim_kind: paper
  claims:
    - {claim: "FB beats the CVPR loss at 0.1 % (Waymo)", from: "WeakMotion [CVPR] (0.1 %)", to: "WeakMotion-FB (0.1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats the CVPR loss at 1 % (Waymo)", from: "WeakMotion [CVPR] (1 %)", to: "WeakMotion-FB (1 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "FB beats the CVPR loss at 100 % (Waymo)", from: "WeakMotion [CVPR] (100 %)", to: "WeakMotion-FB (100 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "NG with 0.001 % beats SelfMotion-NG (Waymo)", from: "SelfMotion-NG (0 %)", to: "WeakMotion-NG (0.001 %)", metrics: [static.mean, slow.mean, fast.mean]}
    - {claim: "full supervision stays ahead of FB (100 %) on fast (Waymo)", from: "WeakMotion-FB (100 %)", to: "MotionNet (full supervision)", metrics: [fast.mean]}

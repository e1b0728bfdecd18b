# Table 1 of the paper (our methods): WeakMotion-FB / CVPR WeakMotion at 0.1 %, 1 %, 100 % masks,
# WeakMotion-NG (0.1 % of one frame per 10) and SelfMotion-NG. Profile: cpu.
name: table1_cpu
title: "Table 1: weakly and self-supervised methods (cpu profile)"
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
seeds: [0, 1, 2]
report:
  columns: [static.mean, static.median, slow.mean, slow.median, fast.mean, fast.median]
  baseline: "SelfMotion-NG (0 %)"

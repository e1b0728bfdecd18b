# Every method once on the cpu profile (issue 6's comparison): WeakMotion-FB at 1 % (both stages) and at
# 100 % (GT masks), raw points, and a second seed of SelfMotion-NG for the noise floor.
name: methods_cpu
title: "Methods on the synthetic cpu profile (one job each)"
base: ../../experiments/cpu/weakmotion_fb.yaml
axes:
  - variants:
      - {label: "WeakMotion-FB (1 %)", set: {data.annotation_ratio: 0.01}, reference: {static: 0.0231, slow: 0.2390, fast: 1.2108}}
      - {label: "WeakMotion-FB (100 %)", set: {data.annotation_ratio: 1.0}, reference: {static: 0.0224, slow: 0.2366, fast: 1.1974}}
      - {label: "raw points (1 %)", set: {method: raw_points}, reference: {static: 0.086, slow: 0.502, fast: 6.093}}
      - {label: "SelfMotion-NG (seed 1)", set: {method: selfmotion_ng, model.name: selfmotionnet, loss.phi: 0.02, seed: 1}, reference: {static: 0.0439, slow: 0.2656, fast: 2.1838}}
report:
  columns: [static.mean, slow.mean, fast.mean, bg_acc, fg_acc, overall_acc]

# Every method once on the cpu profile (issue 6's comparison): WeakMotion-FB at 1 % (both stages) and at
# 100 % (GT masks), raw points with the same FG/BG head, WeakMotion-NG (0.1 % of one frame in 10) and the
# CVPR'23 WeakMotion (CCD loss, weights 1 and 1). SelfMotion-NG's three seeds are in noise_floor.yaml.
name: methods_cpu
title: "Methods on the synthetic cpu profile (one job each)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
axes:
  - variants:
      - {label: "WeakMotion-FB (1 %)", set: {data.annotation_ratio: 0.01}, reference: {static: 0.0231, slow: 0.2390, fast: 1.2108, bg_acc: 0.956, fg_acc: 0.920, overall_acc: 0.954}}
      - {label: "WeakMotion-FB (100 %)", set: {data.annotation_ratio: 1.0}, reference: {static: 0.0224, slow: 0.2366, fast: 1.1974, bg_acc: 0.937, fg_acc: 0.951, overall_acc: 0.938}}
      - {label: "raw points (1 %)", set: {method: raw_points}, reference: {static: 0.086, slow: 0.502, fast: 6.093, bg_acc: 0.84, fg_acc: 0.97, overall_acc: 0.85}}
      - {label: "WeakMotion-NG (0.01 %)", set: {method: weakmotion_ng, loss.phi: 0.005, data.annotation_ratio: 0.001, data.annotation_mode: one_frame_per_sequence}, reference: {static: 0.0370, slow: 0.2470, fast: 1.6420, bg_acc: 0.96, fg_acc: 0.76, overall_acc: 0.94}}
      - {label: "WeakMotion CVPR'23 (1 %)", set: {method: weakmotion_cvpr, loss.preset: ccd_cvpr, loss.phi: 0.005, train.beta2: 1.0}, reference: {static: 0.0558, slow: 0.4337, fast: 1.7823}}
report:
  columns: [static.mean, oracle_fgbg.static, no_zeroing.static, slow.mean, fast.mean, bg_acc, fg_acc, overall_acc]

# bf16 against fp32 on the cpu profile: does `train.precision: bf16` (1.2x a job here) keep the metrics within
# the seed noise? SelfMotion-NG (the fp32 runs are those of sweeps/cpu/table9.yaml and ground_ng.yaml) and
# the Table 6 row (h) RCCD + smooth at 1 % masks (its bf16 runs are those of sweeps/cpu/table6.yaml).
name: bf16_cpu
title: "bf16 against fp32 (cpu profile, 3 seeds)"
base: ../../experiments/cpu/selfmotion_ng.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
axes:
  - variants:
      - {label: "SelfMotion-NG", set: {}}
      - {label: "Table 6 (h) RCCD + smooth", set: {method: weakmotion_fb, model.name: selfmotionnet, loss.preset: rccd_smooth, loss.phi: 1.0, loss.alpha_bg: 0.1, data.annotation_ratio: 0.01, data.annotation_mode: per_frame}}
  - grid: {train.precision: [fp32, bf16]}
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean]

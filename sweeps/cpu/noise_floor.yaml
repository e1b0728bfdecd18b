# The noise floor of the cpu profile: SelfMotion-NG with three seeds (issue 6). Seed-to-seed std here is
# what the single-seed ablation tables are read against.
name: noise_floor_cpu
title: "SelfMotion-NG, three seeds (cpu profile): the noise floor"
base: ../../experiments/cpu/selfmotion_ng.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
axes:
  - variants:
      - {label: "SelfMotion-NG", set: {}, reference: {static: 0.0439, slow: 0.2656, fast: 2.1838}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, static.median, oracle_fgbg.static, slow.mean, slow.median, fast.mean, fast.median]

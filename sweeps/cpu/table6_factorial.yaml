# Table 6 of the paper as a factorial grid over its four axes (WeakMotion-FB, 1 % masks, no segmentation
# head, as rows (a)-(h)): penalty x past term x confidence reweighting x smoothness. Reweighting needs the
# past term (the consistency weights compare the future and past fits), so it is excluded without it:
# 4 x (1 + 2) x 2 = 24 cells. The paper's rows (a)-(h) are cells of this grid and share their run ids with
# sweeps/cpu/table6.yaml's preset spelling ((f) is l1 + past + reweight, the CVPR loss in the paper's sum).
name: table6_factorial_cpu
title: "Table 6 as a factorial grid: penalty x past term x reweighting x smoothness (WeakMotion-FB, 1 % masks, cpu profile, bf16)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  model.name: selfmotionnet
  train.precision: bf16   # as sweeps/cpu/table6.yaml
axes:
  - grid:
      loss.penalty.name: [l2, l1, welsch_leclerc, geman_mcclure]
      loss.past_term: [false, true]
      loss.reweight: [false, true]
      loss.smooth_weight: [0.0, 1.0]
exclude:
  - {loss.past_term: false, loss.reweight: true}
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "loss.penalty.name=l2 / loss.past_term=false / loss.reweight=false / loss.smooth_weight=0.0"

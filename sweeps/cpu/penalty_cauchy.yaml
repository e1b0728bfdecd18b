# The README's worked example "compare a new loss variant": the Cauchy penalty (src/loss/penalty.cpp, one
# function and one registration line) against the paper's four penalties, each inside the paper's full loss
# (RCCD + smoothness: past term, confidence reweighting, smoothness), WeakMotion-FB with 100 % masks on the
# cpu profile (no PreSegNet stage), three seeds.
name: penalty_cauchy_cpu
title: "A new penalty against the paper's: RCCD + smooth with each penalty (WeakMotion-FB, 100 % masks, cpu profile)"
base: ../../experiments/cpu/weakmotion_fb.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
  data.annotation_ratio: 1.0
  loss.preset: rccd_smooth
axes:
  - grid:
      loss.penalty.name: [geman_mcclure, l2, l1, welsch_leclerc, cauchy]
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "loss.penalty.name=geman_mcclure"

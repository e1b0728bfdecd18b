# The cpu profile's class weights, re-checked on val (issue 42). The profile's alpha_bg 0.1 (the FG/BG head's
# background weight) and phi_bg 1.0 (the background's static weight in the motion loss) came from one-seed
# probes on the first world whose split the findings did not name (docs/old-data/findings-40-scenes.md, "Class
# weights"). Here, on the cpu benchmark's world and recipe (the L1 start), read on val at 3 seeds: WeakMotion-FB
# (1 %) with the profile's weights (the recipe probe's runs: sweeps/cpu/recipe.yaml), with the paper's nuScenes
# weights (0.005, 0.005), and with the profile's head weight but the paper's static weight (0.1, 0.005).
name: class_weights_cpu
title: "Class weights on val: the cpu profile's (alpha_bg 0.1, phi_bg 1.0) against the paper's (0.005, 0.005) (WeakMotion-FB 1 %, fp32, 3 seeds)"
base: ../../experiments/cpu/weakmotion_fb.yaml
axes:
  - variants:
      - {label: "profile (0.1, 1.0)", set: {}}
      - {label: "paper (0.005, 0.005)", set: {loss.alpha_bg: 0.005, loss.phi: 0.005}}
      - {label: "head 0.1, static 0.005", set: {loss.phi: 0.005}}
seeds: [0, 1, 2]
report:
  split: val
  columns: [static.mean, slow.mean, fast.mean, bg_acc, fg_acc]
  calibration: [zero_motion]
  baseline: "profile (0.1, 1.0)"
  claim_kind: diagnostic
  claims:
    - {claim: "the paper's weights against the profile's", from: "profile (0.1, 1.0)", to: "paper (0.005, 0.005)", metrics: [static.mean, slow.mean, fast.mean], expect: higher}
    - {claim: "the paper's weights against the profile's", from: "profile (0.1, 1.0)", to: "paper (0.005, 0.005)", metrics: [bg_acc], expect: lower}
    - {claim: "the paper's static weight against the profile's", from: "profile (0.1, 1.0)", to: "head 0.1, static 0.005", metrics: [static.mean, slow.mean, fast.mean], expect: higher}

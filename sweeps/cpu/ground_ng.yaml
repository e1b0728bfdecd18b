# Does a better ground mask give better motion? The two methods that learn from non-ground points
# (WeakMotion-NG, SelfMotion-NG) on the cpu profile, with the paper's RANSAC and with the zone model
# (KITTI scan IoU 0.890 vs 0.927, docs/old-data/findings-40-scenes.md "Ground segmentation"). The segmenter is a data key:
# each one builds its own cache.
name: ground_ng_cpu
title: "Ground segmenter for the non-ground methods (cpu profile)"
base: ../../experiments/cpu/weakmotion_ng.yaml
overrides:
  loss.penalty_warmup_epochs: 0   # the paper's start, as before the cpu profile's L1 start (issue 42): these runs' ids
  data.dataset: results/data/synth-cpu   # the first benchmark's 40-scene world (docs/old-data/): these runs' ids
axes:
  - variants:
      - {label: "WeakMotion-NG", set: {}}
      # experiments/cpu/selfmotion_ng.yaml spelled as changes to the base (the same run ids)
      - label: "SelfMotion-NG"
        set: {method: selfmotion_ng, model.name: selfmotionnet, loss.phi: 0.02, loss.alpha_bg: 0.005,
              data.annotation_ratio: 0.01, data.annotation_mode: per_frame}
  - grid:
      data.ground.method: [ransac, zones]
seeds: [0, 1, 2]
report:
  columns: [static.mean, slow.mean, fast.mean]
  baseline: "WeakMotion-NG / data.ground.method=ransac"

# Tables 2 and 8 of the paper: FG/BG segmentation accuracy of the WeakMotionNet head (test split) for
# WeakMotion-NG and WeakMotion-FB at 0.1 %, 1 %, 100 %. Profile: paper.
name: table2_paper
title: "Table 2: FG/BG segmentation of the WeakMotionNet head (paper profile)"
base: ../../experiments/paper/weakmotion_fb.yaml
axes:
  - variants:
      - {label: "WeakMotion-NG (0.01 %)", set: {method: weakmotion_ng, data.annotation_ratio: 0.001, data.annotation_mode: one_frame_per_sequence}, reference: {bg_acc: 0.956, fg_acc: 0.757, overall_acc: 0.944}}
      - {label: "WeakMotion-FB (0.1 %)", set: {data.annotation_ratio: 0.001}, reference: {bg_acc: 0.957, fg_acc: 0.879, overall_acc: 0.952}}
      - {label: "WeakMotion-FB (1.0 %)", set: {data.annotation_ratio: 0.01}, reference: {bg_acc: 0.956, fg_acc: 0.920, overall_acc: 0.954}}
      - {label: "WeakMotion-FB (100 %)", set: {data.annotation_ratio: 1.0}, reference: {bg_acc: 0.937, fg_acc: 0.951, overall_acc: 0.938}}
seeds: [0, 1, 2]
report:
  columns: [bg_acc, fg_acc, overall_acc]

name: s
base: base.yaml
seeds: [0, 1, 0]
seeds: [2]
axes:
  - grid: {train.epochs: [1, 2]}
  - grid: {train.epochs: [1, 2]}

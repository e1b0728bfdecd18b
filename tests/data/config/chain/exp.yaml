# A two-level base chain: exp -> (cpu -> common), more.
base: [cpu.yaml, extra/more.yaml]
seed: 3
train:
  lr: 0.001

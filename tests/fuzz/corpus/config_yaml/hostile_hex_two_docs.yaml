method: selfmotion_ng
profile: tiny
train: {lr: 0x1p-10}
---
seed: 1

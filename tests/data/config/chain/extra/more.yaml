data:
  x_range: [-16, 16]
  y_range: [-16, 16]
loss: !replace
  preset: rccd

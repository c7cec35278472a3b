extends: base/cpu
description: CPU smoke evaluation on the synthetic benchmark (embedded mesh simulator, no download)
sim:
  backend: mesh
bench:
  name: synthetic
  split: val_unseen
eval:
  workers: 1

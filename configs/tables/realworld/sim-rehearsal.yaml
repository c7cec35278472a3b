# CPU rehearsal of the protocol of Table "Real-world execution efficiency"
# (commands/table_realworld.sh rehearsal): a simulated robot on synthetic val_unseen episodes with
# the camera 1.5 m above ground, synchronous execution and the paper's mean network overhead (272 ms
# per call) added to every request; same trial log and metrics as the Go2. Not a paper number.
extends: base/cpu
description: 'CPU rehearsal of Table "Real-world execution efficiency": simulated robot, camera 1.5 m, +272 ms per call (not a paper number)'
sim:
  backend: mesh
  camera_height_m: 1.5
bench:
  name: synthetic
  split: val_unseen
robot:
  asynchronous: false
  sim_network_delay_s: 0.272

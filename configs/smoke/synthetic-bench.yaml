extends: base/cpu
description: The default synthetic benchmark (9 procedural houses, train / val_seen / val_unseen) - builds on a laptop CPU in about a minute
bench:
  build_synthetic: true
  name: synthetic
  synthetic_dir: data/synthetic

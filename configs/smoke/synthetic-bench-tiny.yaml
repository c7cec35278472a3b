extends: smoke/synthetic-bench
description: A seconds-scale synthetic benchmark (2 small houses, a few episodes per split) for CI and tests
bench:
  synthetic_dir: data/synthetic-tiny
  houses_train: 1
  houses_val_unseen: 1
  houses_val_dev: 1
  episodes_per_house: 4
  val_seen_per_house: 2
  min_house_area_m2: 30
  max_house_area_m2: 50
  min_geodesic_m: 2.0
  max_geodesic_m: 12.0

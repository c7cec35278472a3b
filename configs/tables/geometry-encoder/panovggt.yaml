# Table "Geometry encoder comparison", row PanoVGGT (Ours): frozen PanoVGGT (official weights,
# 1036x518 full panorama, last aggregator layer 2048-d), same fusion, token budget and CGE.
extends: tables/main/base
description: Table "Geometry encoder comparison", row PanoVGGT (training; = R2R + RxR row of Table "Training data composition")
policy:
  geometry:
    encoder: panovggt
    input_size: [1036, 518]

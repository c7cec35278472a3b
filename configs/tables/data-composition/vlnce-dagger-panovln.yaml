# Table "Training data composition", row R2R + RxR + DAgger + PanoVLN (= the full PanoVLN of Table
# "Simulation benchmark comparison"); our data in data/panovln/episodes/train (panovln build-data -c
# tables/main/build-data --out data/panovln).
extends: tables/main/panovln
description: Table "Training data composition", row R2R + RxR + DAgger + PanoVLN (training; = PanoVLN)

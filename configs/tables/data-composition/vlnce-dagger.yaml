# Table "Training data composition", row R2R + RxR + DAgger (= PanoVLN† of Table "Simulation
# benchmark comparison"); DAgger: one round, beta 0.5 (tables/main/panovln-dagger-only).
extends: tables/main/panovln-dagger-only
description: Table "Training data composition", row R2R + RxR + DAgger (training; = PanoVLN†)

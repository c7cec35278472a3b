# Table "Geometry encoder comparison", row None: no geometry encoder (the geometry-free H=18
# checkpoint of Table "Execution strategy comparison", row CGE), R2R-CE + RxR-CE, CGE.
extends: tables/main/base
description: Table "Geometry encoder comparison", row None (training; = CGE row of Table "Execution strategy comparison")
policy:
  geometry:
    encoder: none

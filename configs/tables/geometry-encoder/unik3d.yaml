# Table "Geometry encoder comparison", row UniK3D: frozen UniK3D ViT-L (hub lpiccinelli/unik3d-vitl,
# needs 'pip install git+https://github.com/lpiccinelli-eth/UniK3D'), last ViT layer 1024-d at
# 1036x518, same fusion, token budget and CGE.
extends: tables/main/base
description: Table "Geometry encoder comparison", row UniK3D (training)
policy:
  geometry:
    encoder: unik3d
    input_size: [1036, 518]

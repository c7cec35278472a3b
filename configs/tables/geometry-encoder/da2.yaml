# Table "Geometry encoder comparison", row DA²: frozen DA-2 SphereViT (hub haodongli/DA-2, needs
# 'pip install "git+https://github.com/EnVision-Research/DA-2#subdirectory=src"'), its DINOv2 ViT-L
# 1024-d at 1036x518, same fusion, token budget and CGE.
extends: tables/main/base
description: Table "Geometry encoder comparison", row DA² (training)
policy:
  geometry:
    encoder: da2
    input_size: [1036, 518]

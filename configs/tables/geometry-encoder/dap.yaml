# Table "Geometry encoder comparison", row DAP: frozen DAP (DINOv3 ViT-L/16, so 1024x512 input);
# placeholders: a checkout of github.com/Insta360-Research-Team/DAP in third_party/DAP and its
# weights (huggingface.co/Insta360-Research/DAP-weights) in checkpoints/DAP-weights/model.pth.
extends: tables/main/base
description: Table "Geometry encoder comparison", row DAP (training; DAP code in third_party/DAP, weights checkpoints/DAP-weights/model.pth)
policy:
  geometry:
    encoder: dap
    input_size: [1024, 512]
    code_dir: third_party/DAP  # placeholder: your DAP checkout
    checkpoint: checkpoints/DAP-weights/model.pth  # placeholder: the DAP weights

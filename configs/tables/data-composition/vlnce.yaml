# Table "Training data composition", row R2R + RxR (VLN-CE data only; no DAgger, no PanoVLN data):
# Qwen3.5-4B + PanoVGGT + CGE, H=18, decision-centric sampling, one epoch on R2R-CE + RxR-CE train
# (the same model as row "PanoVGGT" of Table "Geometry encoder comparison").
extends: tables/main/base
description: Table "Training data composition", row R2R + RxR (training)

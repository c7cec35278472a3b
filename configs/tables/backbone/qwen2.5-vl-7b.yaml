# Table "VLM backbone comparison", row Qwen2.5-VL-7B: the PanoVLN recipe (full training data,
# PanoVGGT, CGE, H=18) with the Qwen2.5-VL-7B-Instruct backbone (fusion projects to its hidden
# size).
extends: tables/main/panovln
description: Table "VLM backbone comparison", row Qwen2.5-VL-7B (training)
policy:
  backbone: qwen2_5_vl
  model_id: Qwen/Qwen2.5-VL-7B-Instruct

# Table "VLM backbone comparison", row Qwen3-VL-4B: the PanoVLN recipe (full training data,
# PanoVGGT, CGE, H=18) with the Qwen3-VL-4B-Instruct backbone (fusion projects to its hidden size).
extends: tables/main/panovln
description: Table "VLM backbone comparison", row Qwen3-VL-4B (training)
policy:
  backbone: qwen3_vl
  model_id: Qwen/Qwen3-VL-4B-Instruct

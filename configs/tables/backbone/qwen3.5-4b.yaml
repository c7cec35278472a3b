# Table "VLM backbone comparison", row Qwen3.5-4B (our default; the same model as PanoVLN of Table
# "Simulation benchmark comparison"): full training data (R2R + RxR + DAgger + PanoVLN), PanoVGGT,
# CGE, H=18.
extends: tables/main/panovln
description: Table "VLM backbone comparison", row Qwen3.5-4B (training; = PanoVLN)
policy:
  backbone: qwen3_5
  model_id: Qwen/Qwen3.5-4B

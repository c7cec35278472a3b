# Table "Real-world execution efficiency" / Figure "Real-world navigation performance", policy
# server: the full PanoVLN checkpoint (placeholder checkpoints/panovln-qwen3.5-4b) in bfloat16 with
# CGE (B=1.2, E_min=4) on a remote GPU (paper: RTX 3090, ~12 GB); listens on all interfaces, bearer
# token from $PANOVLN_TOKEN. 'panovln serve-robot --server -c tables/realworld/server'.
extends: tables/main/panovln
description: 'Table "Real-world execution efficiency": policy server, PanoVLN checkpoint placeholder checkpoints/panovln-qwen3.5-4b, bf16, CGE'
policy:
  checkpoint: checkpoints/panovln-qwen3.5-4b  # placeholder: your trained checkpoint
  dtype: bfloat16
robot:
  host: 0.0.0.0
  port: 8765
  token_env: PANOVLN_TOKEN

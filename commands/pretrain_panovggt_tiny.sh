#!/usr/bin/env bash
# Pretrain the tiny PanoVGGT geometry encoder (smoke/pretrain-panovggt-tiny: RGB -> range panoramas of the
# 30 train houses of data/synthetic-train30, 8,000 steps, ~15 min on 1 CPU core), measured on the unseen
# val_dev houses of data/synthetic (AbsRel / RMSE / delta<1.25 against constant- and row-median baselines,
# $OUT/metrics.json). Re-running resumes ($OUT/checkpoint.pt; the rendered pairs in $OUT/data are reused).
# TRAIN_POLICY=1 then trains the tiny policy with the frozen encoder fused into its current-image tokens
# (smoke/train-tiny-panovggt) into $POLICY_OUT. Extra arguments go to the pretraining.
set -euo pipefail
OUT=${OUT:-runs/panovggt-tiny-depth}
TRAIN_POLICY=${TRAIN_POLICY:-0}
POLICY_OUT=${POLICY_OUT:-runs/tiny-panovggt}
panovln train --geometry-pretrain -c smoke/pretrain-panovggt-tiny --out "$OUT" --resume "$@"
if [[ $TRAIN_POLICY == 1 ]]; then
  [[ -d "$POLICY_OUT/final" ]] || panovln train -c smoke/train-tiny-panovggt --out "$POLICY_OUT" --resume \
    --set "policy.geometry.checkpoint=$OUT/panovggt-tiny-depth.safetensors"
fi

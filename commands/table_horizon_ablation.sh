#!/usr/bin/env bash
# Horizon ablation (paper Fig. "action_horizon"): ERP vs perspective at H in {1,2,4,8,12,18,24}, geometry-free,
# random-start sampling, 4,000 updates; evaluation executes six actions per call on R2R-CE val_unseen.
#   NPROC=8 OUT=runs/horizon commands/table_horizon_ablation.sh
# Every point is the preset tables/horizon-ablation/base plus flags: 'panovln train --horizon H
# --observation OBS', and the same values for 'panovln eval' as --set policy.horizon=H
# --set policy.observation=OBS. Extra arguments go to every panovln train.
set -euo pipefail
NPROC=${NPROC:-8}
OUT=${OUT:-runs/horizon-ablation}
BENCH=${BENCH:-r2r}
preset=tables/horizon-ablation/base
for obs in erp perspective; do
  for h in 1 2 4 8 12 18 24; do
    run=$OUT/${obs}-h${h}
    panovln train -c "$preset" --horizon "$h" --observation "$obs" --out "$run" --nproc-per-node "$NPROC" "$@"
    panovln eval -c "$preset" --set "policy.horizon=$h" --set "policy.observation=$obs" --bench "$BENCH" \
      --split val_unseen --checkpoint "$run/final" --fixed 6 --out "$run/eval-val_unseen"
  done
done
panovln metrics "$OUT"/*/eval-val_unseen

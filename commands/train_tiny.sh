#!/usr/bin/env bash
# Train the tiny CPU policy (smoke/train-tiny: 30-house synthetic train split, 9,000 updates, ~28 min on
# 2 cores) and evaluate it on the default synthetic val_unseen split against the reference policies.
# checkpoints/tiny-synthetic is $OUT/final of this run (see its README.md);
# CKPT=checkpoints/step-004000 evaluates an intermediate checkpoint; EPISODES limits val_unseen (all 60).
set -euo pipefail
OUT=${OUT:-runs/tiny-synthetic-9k}
CKPT=${CKPT:-final}
EPISODES=${EPISODES:-60}
WORKERS=${WORKERS:-2}
[[ -d "$OUT/final" ]] || panovln train -c smoke/train-tiny --out "$OUT" "$@"
for exec in "--cge" "--fixed 1" "--fixed 18"; do
  tag=$(echo "$exec" | tr -d ' -')
  panovln eval --bench synthetic --checkpoint "$OUT/$CKPT" $exec --episodes "$EPISODES" --workers "$WORKERS" \
    --out "$OUT/eval-$tag"
done
panovln eval --bench synthetic --policy random --cge --episodes "$EPISODES" --out "$OUT/eval-random"
panovln eval --bench synthetic --policy forward --cge --episodes "$EPISODES" --out "$OUT/eval-forward"
panovln metrics "$OUT"/eval-*

#!/usr/bin/env bash
# Train the tiny CPU policy (smoke/train-tiny: 30-house synthetic train split, 6,000 updates, ~30 min on
# 2 cores) and evaluate it on the default synthetic val_unseen split against the reference policies:
# checkpoints/tiny-synthetic is $OUT/final of this run (see its README.md). DAGGER=1 adds one DAgger
# round (60 rollouts, beta 0.2, 2,500 more updates) and evaluates $OUT/dagger-r1/final instead (it
# measured worse: SR 3.3 vs 8.3). EPISODES limits val_unseen (all 60; fixed 1 uses at most 20: 500
# policy calls per episode).
set -euo pipefail
OUT=${OUT:-runs/tiny-synthetic}
DAGGER=${DAGGER:-0}
EPISODES=${EPISODES:-60}
WORKERS=${WORKERS:-2}
CKPT=final
[[ -d "$OUT/final" ]] || panovln train -c smoke/train-tiny --out "$OUT" "$@"
if [[ $DAGGER == 1 ]]; then
  CKPT=dagger-r1/final
  [[ -d "$OUT/$CKPT" ]] || panovln train -c smoke/train-tiny --out "$OUT" --resume --dagger 1 \
    --set train.max_steps=2500 --set train.dagger_episodes=60 --set "train.dagger_beta=[0.2]" "$@"
fi
for exec in "--cge" "--fixed 1" "--fixed 18"; do
  tag=$(echo "$exec" | tr -d ' -')
  n=$EPISODES; [[ $tag == fixed1 && $n -gt 20 ]] && n=20
  panovln eval --bench synthetic --checkpoint "$OUT/$CKPT" $exec --episodes "$n" --workers "$WORKERS" \
    --out "$OUT/eval-$tag"
done
panovln eval --bench synthetic --policy random --cge --episodes "$EPISODES" --out "$OUT/eval-random"
panovln eval --bench synthetic --policy forward --cge --episodes "$EPISODES" --out "$OUT/eval-forward"
panovln metrics "$OUT"/eval-*

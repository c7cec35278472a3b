#!/usr/bin/env bash
# Train the shipped tiny navigator (checkpoints/tiny-synthetic) and measure it the way its README reports:
#   1. behaviour cloning on the 30-house train split + recovery roll-outs (+ the depth geometry encoder):
#      PRESET (default smoke/train-tiny-depth), 6,000 updates;
#   2. DAGGER_ROUNDS (default 1) DAgger rounds from the trained policy (DAGGER_EPISODES roll-outs, beta
#      DAGGER_BETA, DAGGER_STEPS more updates on the aggregate);
#   3. selection on val_dev (houses never trained on, not val_unseen): every phase's final checkpoint;
#   4. the report: val_unseen of the default benchmark and val_unseen of a benchmark built with another
#      bench.seed (houses nobody trained or selected on), with the reference policies.
# Resumable: re-running skips finished phases and evaluations. Extra arguments go to 'panovln train'.
set -euo pipefail
OUT=${OUT:-runs/navigator}
PRESET=${PRESET:-smoke/train-tiny-depth}
DAGGER_ROUNDS=${DAGGER_ROUNDS:-1}
DAGGER_EPISODES=${DAGGER_EPISODES:-300}
DAGGER_BETA=${DAGGER_BETA:-0.3}
DAGGER_STEPS=${DAGGER_STEPS:-3000}
WORKERS=${WORKERS:-2}
SEED_BENCH=(--set bench.seed=1 --set bench.synthetic_dir=data/synthetic-seed1 --set bench.houses_val_dev=0)

[[ -d "$OUT/final" ]] || panovln train -c "$PRESET" --out "$OUT" --resume "$@"
ckpts=("$OUT/final")
if (( DAGGER_ROUNDS > 0 )); then
  [[ -d "$OUT/dagger-r$DAGGER_ROUNDS/final" ]] || panovln train -c "$PRESET" --out "$OUT" --resume \
    --dagger "$DAGGER_ROUNDS" --set train.max_steps="$DAGGER_STEPS" --set train.dagger_episodes="$DAGGER_EPISODES" \
    --set "train.dagger_beta=[$DAGGER_BETA]" "$@"
  for r in $(seq 1 "$DAGGER_ROUNDS"); do ckpts+=("$OUT/dagger-r$r/final"); done
fi
evals=()
for ck in "${ckpts[@]}"; do
  tag=$(basename "$(dirname "$ck")"); [[ $ck == "$OUT/final" ]] && tag=bc
  panovln eval --bench synthetic --split val_dev --checkpoint "$ck" --cge --workers "$WORKERS" --out "$OUT/eval-val_dev-$tag"
  evals+=("$OUT/eval-val_dev-$tag")
done
panovln metrics "${evals[@]}" --behaviour
# the checkpoint chosen on val_dev (highest SR, then SPL) is reported on val_unseen and on the second seed
best=$(python - "${evals[@]}" <<'PY'
import json, sys
runs = [(json.load(open(f"{r}/summary.json")), r) for r in sys.argv[1:]]
print(max(runs, key=lambda x: (x[0]["SR"], x[0]["SPL"]))[1])
PY
)
tag=${best##*-val_dev-}; ck="$OUT/final"; [[ $tag == bc ]] || ck="$OUT/$tag/final"
echo "selected on val_dev: $ck"
panovln eval --bench synthetic --split val_unseen --checkpoint "$ck" --cge --workers "$WORKERS" --out "$OUT/eval-val_unseen"
panovln eval --bench synthetic --split val_unseen --checkpoint "$ck" --cge --workers "$WORKERS" "${SEED_BENCH[@]}" \
  --out "$OUT/eval-seed1-val_unseen"
for p in random forward oracle; do
  panovln eval --bench synthetic --split val_unseen --policy "$p" --cge --out "$OUT/eval-val_unseen-$p"
done
panovln metrics "$OUT/eval-val_unseen" "$OUT/eval-seed1-val_unseen" "$OUT"/eval-val_unseen-* --behaviour

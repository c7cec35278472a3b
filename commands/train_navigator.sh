#!/usr/bin/env bash
# Train the shipped tiny navigator (checkpoints/tiny-synthetic-depth) and measure it the way its README reports:
#   1. behaviour cloning on the 30-house train split + recovery roll-outs + the simulator-depth geometry
#      encoder with positional patch features: PRESET (default smoke/train-tiny-depth-pos), 20,000 updates;
#   2. DAGGER_ROUNDS (default 1) DAgger rounds from the trained policy (DAGGER_EPISODES roll-outs, beta
#      DAGGER_BETA, DAGGER_STEPS more updates on the aggregate at the fine-tuning rates DAGGER_LR);
#   3. selection on val_dev (houses never trained on, not val_unseen): the BC checkpoints at SELECT_STEPS
#      and every phase's final checkpoint;
#   4. the report: val_unseen of the default benchmark and val_unseen of a benchmark built with another
#      bench.seed (houses nobody trained or selected on), with the reference policies.
# Resumable: re-running skips finished phases and evaluations. Extra arguments go to 'panovln train'.
# One torch thread per process (OMP_NUM_THREADS=1): with two processes on two cores, OpenMP's spinning
# threads made training ~5x slower.
set -euo pipefail
OUT=${OUT:-runs/navigator}
PRESET=${PRESET:-smoke/train-tiny-depth-pos}
DAGGER_ROUNDS=${DAGGER_ROUNDS:-1}
DAGGER_EPISODES=${DAGGER_EPISODES:-300}
DAGGER_BETA=${DAGGER_BETA:-0.3}
DAGGER_STEPS=${DAGGER_STEPS:-3000}
DAGGER_LR=${DAGGER_LR:-1e-3}  # language + projector; vision + merger at a tenth
SELECT_STEPS=${SELECT_STEPS:-"10000 14000 17000"}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
WORKERS=${WORKERS:-2}
SEED_BENCH=(--set bench.seed=1 --set bench.synthetic_dir=data/synthetic-seed1 --set bench.houses_val_dev=0)

[[ -d "$OUT/final" ]] || panovln train -c "$PRESET" --out "$OUT" --resume "$@"
ckpts=()
for st in $SELECT_STEPS; do d=$(printf "%s/checkpoints/step-%06d" "$OUT" "$st"); [[ -d $d ]] && ckpts+=("$d"); done
ckpts+=("$OUT/final")
if (( DAGGER_ROUNDS > 0 )); then
  [[ -d "$OUT/dagger-r$DAGGER_ROUNDS/final" ]] || panovln train -c "$PRESET" --out "$OUT" --resume \
    --dagger "$DAGGER_ROUNDS" --set train.max_steps="$DAGGER_STEPS" --set train.dagger_episodes="$DAGGER_EPISODES" \
    --set "train.dagger_beta=[$DAGGER_BETA]" --set train.language_lr="$DAGGER_LR" --set train.projector_lr="$DAGGER_LR" \
    --set train.vision_lr="$(python -c "print($DAGGER_LR / 10)")" --set train.merger_lr="$(python -c "print($DAGGER_LR / 10)")" "$@"
  for r in $(seq 1 "$DAGGER_ROUNDS"); do ckpts+=("$OUT/dagger-r$r/final"); done
fi
evals=()
for ck in "${ckpts[@]}"; do
  tag=$(basename "$(dirname "$ck")"); [[ $ck == "$OUT/final" ]] && tag=bc
  [[ $ck == */checkpoints/step-* ]] && tag=bc-$(basename "$ck")
  [[ -f "$OUT/eval-val_dev-$tag/summary.json" ]] || \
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
tag=${best##*-val_dev-}
case $tag in bc) ck="$OUT/final" ;; bc-step-*) ck="$OUT/checkpoints/${tag#bc-}" ;; *) ck="$OUT/$tag/final" ;; esac
echo "selected on val_dev: $ck"
panovln eval --bench synthetic --split val_unseen --checkpoint "$ck" --cge --workers "$WORKERS" --out "$OUT/eval-val_unseen"
panovln eval --bench synthetic --split val_unseen --checkpoint "$ck" --cge --workers "$WORKERS" "${SEED_BENCH[@]}" \
  --out "$OUT/eval-seed1-val_unseen"
for p in random forward oracle; do
  panovln eval --bench synthetic --split val_unseen --policy "$p" --cge --out "$OUT/eval-val_unseen-$p"
done
panovln metrics "$OUT/eval-val_unseen" "$OUT/eval-seed1-val_unseen" "$OUT"/eval-val_unseen-* --behaviour

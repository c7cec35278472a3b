#!/usr/bin/env bash
# The stopping levers of issue 14 measured on 2026-12-25 (results/levers/stop-levers.md), resumable:
#   1. policy.stop_verifier_confirm: the shipped verifier also asks for a stop where it is confident
#      (evaluation only; CONFIRM / CONFIRM_Q selected on val_dev with benchmarks/stop_confirm_offline.py
#      over a default val_dev run, whose plans record goal_room_p and stop_q);
#   2. train.stop_radius_m: fine-tune the shipped navigator for STEPS updates on stop-region labels
#      (RADIUS m, and 0.75 m), against the same fine-tune on the unchanged labels (the control), both from
#      checkpoints/tiny-synthetic-depth at peak LR 3e-4 (vision and merger 3e-5), evaluated on val_dev with
#      the shipped verifier (the panovln eval default).
# Environment: OUT (runs/levers), CONFIRM (0.9), CONFIRM_Q (0.2), RADIUS (1.5), STEPS (3000), WORKERS (2),
# FRAMES (the training frame cache, data/frames-train30).
set -euo pipefail
OUT=${OUT:-runs/levers}
CONFIRM=${CONFIRM:-0.9}
CONFIRM_Q=${CONFIRM_Q:-0.2}
RADIUS=${RADIUS:-1.5}
STEPS=${STEPS:-3000}
WORKERS=${WORKERS:-2}
FRAMES=${FRAMES:-data/frames-train30}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
SEED_BENCH=(--set bench.seed=1 --set bench.synthetic_dir=data/synthetic-seed1 --set bench.houses_val_dev=0)
mkdir -p "$OUT"

evaluate() {  # NAME SPLIT [flags…]: one evaluation, skipped when its summary exists
  local name=$1 split=$2; shift 2
  [[ -f "$OUT/$name/summary.json" ]] && return 0
  panovln eval --bench synthetic --split "$split" --cge --workers "$WORKERS" --out "$OUT/$name" "$@"
}

# 1. the confirm rule: the default run (records stop_q), the offline sweep, the selected setting for real
evaluate sq-val_dev val_dev
python benchmarks/stop_confirm_offline.py "$OUT/sq-val_dev" | tee "$OUT/stop-confirm-offline.md"
confirm=(--set "policy.stop_verifier_confirm=$CONFIRM" --set "policy.stop_verifier_confirm_q=$CONFIRM_Q")
evaluate confirm-val_dev val_dev "${confirm[@]}"
evaluate confirm-val_unseen val_unseen "${confirm[@]}"
[[ -f "$OUT/confirm-seed1/summary.json" ]] || panovln eval --split val_unseen --cge --workers "$WORKERS" \
  "${confirm[@]}" "${SEED_BENCH[@]}" --out "$OUT/confirm-seed1"

# 2. stop-region labels against the control, same fine-tune
finetune() {  # NAME [--set …]: STEPS updates from the shipped navigator (resumable)
  local name=$1; shift
  [[ -d "$OUT/$name/final" ]] && return 0
  # the recovery roll-outs do not depend on the labels: reuse the first fine-tune's (~12 min each otherwise)
  if [[ ! -f "$OUT/$name/recovery.rank0.json" && -f "$OUT/ft-stoprad15/recovery.rank0.json" ]]; then
    mkdir -p "$OUT/$name" && cp "$OUT/ft-stoprad15/recovery.rank0.json" "$OUT/$name/"
  fi
  panovln train -c smoke/train-tiny-depth-pos --out "$OUT/$name" --resume \
    --set policy.checkpoint=checkpoints/tiny-synthetic-depth --set "train.frame_cache_dir=$FRAMES" \
    --set "train.max_steps=$STEPS" --set train.language_lr=3e-4 --set train.projector_lr=3e-4 \
    --set train.vision_lr=3e-5 --set train.merger_lr=3e-5 "$@"
}
finetune ft-stoprad15 --set "train.stop_radius_m=$RADIUS"
finetune ft-stoprad075 --set "train.stop_radius_m=0.75"
finetune ft-control
verifier=(--set policy.stop_verifier=checkpoints/tiny-goal-room-verifier --set policy.stop_verifier_threshold=0.9)
for name in ft-stoprad15 ft-stoprad075 ft-control; do  # with the shipped verifier, as panovln eval runs the shipped navigator
  evaluate "$name-val_dev" val_dev --checkpoint "$OUT/$name/final" "${verifier[@]}"
done
runs=("$OUT/sq-val_dev" "$OUT/ft-control-val_dev" "$OUT/ft-stoprad075-val_dev" "$OUT/ft-stoprad15-val_dev")
panovln metrics "${runs[@]}" --paired --format md
panovln metrics "${runs[@]}" --behaviour --format md

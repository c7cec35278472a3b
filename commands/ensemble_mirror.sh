#!/usr/bin/env bash
# Issue 14's two training levers of 2026-12-25 (finished that day, both negative: results/levers/ensemble-mirror.md),
# resumable:
#   1. an independently initialised second navigator (the shipped recipe with policy.seed=43) for
#      policy.ensemble with the shipped navigator;
#   2. the shipped recipe with train.mirror_augment (every state also as its mirror image).
# Both train 20,000 updates at once, one core each (a run whose directory has no checkpoint starts from its
# committed one in IN_PROGRESS/NAME, default checkpoints/in-progress, if there), then SELECT_STEPS of each are evaluated on val_dev
# with the shipped stop verifier, beside the default (`panovln eval`'s shipped navigator + verifier), paired.
# val_unseen and the second seed are for after selection (not here).
# Environment: OUT (runs/levers), STEPS (20000), SELECT_STEPS ("14000 17000 20000"; STEPS means the final
# checkpoint), WORKERS (eval processes, 2), EPISODES (per evaluation, 0 = all 60 of val_dev), BENCH_SETS (--set
# flags for every call), TRAIN_SETS (training only; default the frame cache data/frames-train30).
set -euo pipefail
OUT=${OUT:-runs/levers}
STEPS=${STEPS:-20000}
SELECT_STEPS=${SELECT_STEPS:-"14000 17000 20000"}
WORKERS=${WORKERS:-2}
EPISODES=${EPISODES:-0}
read -r -a bench_sets <<< "${BENCH_SETS:-}"
read -r -a train_sets <<< "${TRAIN_SETS:---set train.frame_cache_dir=data/frames-train30}"
episodes=(); if (( EPISODES > 0 )); then episodes=(--episodes "$EPISODES"); fi
IN_PROGRESS=${IN_PROGRESS:-checkpoints/in-progress}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
VERIFIER=(--set policy.stop_verifier=checkpoints/tiny-goal-room-verifier --set policy.stop_verifier_threshold=0.9)
mkdir -p "$OUT"

train() {  # NAME [--set …]: the shipped recipe into OUT/NAME (resumable)
  local name=$1 out=$OUT/$1; shift
  [[ -d "$out/final" ]] && return 0
  local seed=$IN_PROGRESS/$name
  mkdir -p "$out"
  if [[ ! -d "$out/checkpoints" && -d "$seed" ]]; then  # resume the committed checkpoint
    mkdir -p "$out/checkpoints" && cp -r "$seed"/step-* "$out/checkpoints/"
    if [[ -f "$seed/metrics.jsonl.gz" ]]; then gunzip -c "$seed/metrics.jsonl.gz" > "$out/metrics.jsonl"; fi
  fi
  # the recovery roll-outs depend on train.seed and the data, not on these levers: reuse the stop-levers' ones
  # (a file rolled out for other data is rolled out again)
  if [[ ! -f "$out/recovery.rank0.json" && -f "$OUT/ft-stoprad15/recovery.rank0.json" ]]; then
    cp "$OUT/ft-stoprad15/recovery.rank0.json" "$out/"
  fi
  panovln train -c smoke/train-tiny-depth-pos --out "$out" --resume --set "train.max_steps=$STEPS" \
    ${bench_sets[@]+"${bench_sets[@]}"} ${train_sets[@]+"${train_sets[@]}"} "$@" > "$out.log" 2>&1
}

evaluate() {  # NAME [flags…]: one val_dev evaluation, skipped when its summary exists
  local name=$1; shift
  [[ -f "$OUT/$name/summary.json" ]] && return 0
  panovln eval --bench synthetic --split val_dev --cge --workers "$WORKERS" --out "$OUT/$name" \
    ${episodes[@]+"${episodes[@]}"} ${bench_sets[@]+"${bench_sets[@]}"} "$@"
}

train seed43 --set policy.seed=43 & ens_pid=$!
train mirror-aug --set train.mirror_augment=true & mir_pid=$!
wait "$ens_pid"
wait "$mir_pid"

evaluate default-val_dev
runs=("$OUT/default-val_dev")
for st in $SELECT_STEPS; do
  ens=$(printf "%s/seed43/checkpoints/step-%06d" "$OUT" "$st")
  mir=$(printf "%s/mirror-aug/checkpoints/step-%06d" "$OUT" "$st")
  if [[ $st == "$STEPS" ]]; then ens=$OUT/seed43/final mir=$OUT/mirror-aug/final; fi
  evaluate "ensemble-$st-val_dev" --set "policy.ensemble=[$ens]"
  evaluate "mirror-aug-$st-val_dev" --checkpoint "$mir" "${VERIFIER[@]}"
  evaluate "mirror-aug-tta-$st-val_dev" --checkpoint "$mir" "${VERIFIER[@]}" --set policy.mirror_tta=true
  runs+=("$OUT/ensemble-$st-val_dev" "$OUT/mirror-aug-$st-val_dev" "$OUT/mirror-aug-tta-$st-val_dev")
done
panovln metrics "${runs[@]}" --paired --format md > "$OUT/ensemble-mirror.md"
panovln metrics "${runs[@]}" --behaviour --format md >> "$OUT/ensemble-mirror.md"
cat "$OUT/ensemble-mirror.md"

#!/usr/bin/env bash
# DAgger at scale (issue 14, lever 2): ROUNDS rounds of roll-outs on ALL training episodes from a trained
# navigator (INIT, default the shipped checkpoints/tiny-synthetic-depth; no behaviour-cloning phase:
# train.dagger_init), a beta schedule, STEPS updates per round on the growing aggregate, and every round's
# policy evaluated on val_dev (the selection split; never val_unseen) and paired against INIT.
#
#   commands/dagger_at_scale.sh                          # 3 rounds: 1 h 37 min on a 2-core machine
#     (measured 2026-12-24, partly shared with evaluations: 16 / 24 / 46 min per round; beta = 0 rolls out ~30 min, the policy rarely stops;
#      results in checkpoints/tiny-synthetic-depth/README.md: SR fell at every round on val_dev)
#   ROUNDS=1 EPISODES=300 commands/dagger_at_scale.sh    # the single 300-episode round measured before
#   BALANCE=true LR=3e-4 OUT=runs/dagger-bal commands/dagger_at_scale.sh   # class-balanced aggregate
#
# Environment: OUT (default runs/dagger-scale), INIT (checkpoint), PRESET (the preset INIT was trained with,
# smoke/train-tiny-depth-pos), ROUNDS (3), BETAS (expert share per round, "[0.3,0.15,0.0]"; the last value
# repeats), STEPS (updates per round, 3000), LR (language + projector peak, 1e-3; vision + merger at a tenth),
# DAGGER_EPISODES (roll-outs per round, 0 = every training episode), BALANCE (true: class-balanced aggregate,
# train.dagger_balance: each round keeps only a subset of its new states with the behaviour-cloning data's
# first-action shares; default false), WORKERS (eval processes, 2), EPISODES
# (val_dev episodes per evaluation, 0 = all 60), BENCH_SETS (--set flags for every call), TRAIN_SETS
# (training only, e.g. --set train.frame_cache_dir=...).
# Output: OUT (the run: OUT/dagger-rR/rollouts.rank0.json with the round's success count, OUT/dagger-rR/final),
# OUT/eval-val_dev-init and OUT/eval-val_dev-rR, OUT/paired-rR/metrics.md (round R minus INIT on the same
# episodes), OUT/behaviour.md (SR, SPL, stop rate, stop precision/recall, collisions per round).
# Resumable: finished rounds and evaluations are skipped; an interrupted round continues with --resume.
set -euo pipefail
OUT=${OUT:-runs/dagger-scale}
INIT=${INIT:-checkpoints/tiny-synthetic-depth}
PRESET=${PRESET:-smoke/train-tiny-depth-pos}
ROUNDS=${ROUNDS:-3}
BETAS=${BETAS:-"[0.3,0.15,0.0]"}
STEPS=${STEPS:-3000}
LR=${LR:-1e-3}
DAGGER_EPISODES=${DAGGER_EPISODES:-0}
BALANCE=${BALANCE:-false}
WORKERS=${WORKERS:-2}
EPISODES=${EPISODES:-0}
read -r -a bench_sets <<< "${BENCH_SETS:-}"
read -r -a train_sets <<< "${TRAIN_SETS:-}"
episodes=(); if (( EPISODES > 0 )); then episodes=(--episodes "$EPISODES"); fi
subset=(); if (( DAGGER_EPISODES > 0 )); then subset=(--set "train.dagger_episodes=$DAGGER_EPISODES"); fi
say() { echo "[dagger-scale] $*"; }
[[ -f $INIT/panovln_policy.json ]] || { echo "dagger_at_scale: INIT=$INIT is not a policy checkpoint" >&2; exit 2; }

if [[ -d $OUT/dagger-r$ROUNDS/final ]]; then
  say "skip: training (done: $OUT/dagger-r$ROUNDS/final)"
else
  resume=(); [[ -f $OUT/meta.json ]] && resume=(--resume)
  vlr=$(python -c "print($LR / 10)")
  say "training: $ROUNDS rounds from $INIT, beta $BETAS, $STEPS updates per round"
  panovln train -c "$PRESET" --out "$OUT" "${resume[@]}" --dagger "$ROUNDS" --set "train.dagger_init=$INIT" \
    --set "train.dagger_beta=$BETAS" --set "train.max_steps=$STEPS" "${subset[@]}" --set "train.dagger_balance=$BALANCE" \
    --set "train.language_lr=$LR" --set "train.projector_lr=$LR" --set "train.vision_lr=$vlr" --set "train.merger_lr=$vlr" \
    "${bench_sets[@]}" "${train_sets[@]}"
fi
evals=()
for tag in init $(seq -f "r%g" 1 "$ROUNDS"); do
  ck=$INIT; [[ $tag != init ]] && ck=$OUT/dagger-$tag/final
  ev=$OUT/eval-val_dev-$tag
  if [[ -f $ev/summary.json ]]; then say "skip: evaluation $ev (done)"; else
    panovln eval --bench synthetic --split val_dev --checkpoint "$ck" --cge --workers "$WORKERS" "${episodes[@]}" \
      "${bench_sets[@]}" --out "$ev"
  fi
  evals+=("$ev")
  if [[ $tag != init ]]; then
    panovln metrics "$ev" "$OUT/eval-val_dev-init" --paired --format md --out "$OUT/paired-$tag" > /dev/null
  fi
done
panovln metrics "${evals[@]}" --behaviour --format md --out "$OUT" > /dev/null
mv "$OUT/metrics.md" "$OUT/behaviour.md"
say "done: $OUT/behaviour.md and OUT/paired-rR/metrics.md (round R − INIT on val_dev)"

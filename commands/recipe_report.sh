#!/usr/bin/env bash
# Recipes against recipes on a large held-out split: every run of every recipe evaluated once on the same
# episodes, then one table of recipe means with two-way bootstrap intervals (runs and episodes resampled),
# the paired difference of the first recipe minus each later one, and Cochran's Q "runs differ" (panovln metrics
# --seeds --paired). A recipe is one training recipe trained from several seeds; one run per recipe works too
# (its interval is then over episodes alone).
#
#   RECIPES="base=CKPT,CKPT,CKPT routes=CKPT,CKPT" commands/recipe_report.sh
#   RECIPES="forward=policy:forward base=checkpoints/tiny-synthetic-depth" HOUSES=3 commands/recipe_report.sh
#
# A run is a checkpoint directory, or policy:NAME for a reference policy (random, forward, oracle).
# The split is the benchmark's val_unseen with HOUSES held-out houses (default 12: 240 episodes, built once into
# BENCH_DIR, default data/synthetic-unseenHOUSES, ~1 min; the held-out houses come from their own seed stream,
# so its first 60 episodes are the default val_unseen's and the training houses are the default's). HOUSES=3 is
# the default benchmark itself (BENCH_DIR default data/synthetic). SPLIT=val_dev does the same with the selection
# split (BENCH_DIR default data/synthetic-devHOUSES, as commands/navigator_levers.sh DEV_HOUSES=N).
# Report on val_unseen only what was selected elsewhere (checkpoints, steps, thresholds picked on val_dev).
#
# Environment: RECIPES (required: NAME=RUN[,RUN...] separated by spaces; the first recipe is the A of every
# paired row A − B), SPLIT (val_unseen | val_dev), HOUSES, BENCH_DIR, BENCH_SETS (--set flags of every call, e.g. a
# tiny benchmark), EVAL_SETS (--set flags of every evaluation, e.g. the stop verifier:
# "--set policy.stop_verifier=checkpoints/tiny-goal-room-verifier --set policy.stop_verifier_threshold=0.9"),
# WORKERS (eval processes, default 1), EPISODES (first N episodes, 0 = all), OUT (default runs/recipe-report).
# One OUT holds one setting (split, houses, benchmark, evaluation flags): OUT/settings.txt records it and a rerun
# with another setting exits 2 instead of mixing evaluations.
# Output: OUT/evals/RUN (one evaluation per run, named after its path), OUT/report.md (the recipes table).
# Resumable: an evaluation with summary.json is skipped, an unfinished one continues (its finished episodes
# are kept); the table is recomputed each time (seconds).
set -euo pipefail
OUT=${OUT:-runs/recipe-report}
SPLIT=${SPLIT:-val_unseen}
HOUSES=${HOUSES:-12}
WORKERS=${WORKERS:-1}
EPISODES=${EPISODES:-0}
RECIPES=${RECIPES:-}
die() { echo "recipe_report: $*" >&2; exit 2; }
[[ -n $RECIPES ]] || die "RECIPES is empty: give NAME=RUN[,RUN...] per recipe, e.g. RECIPES=\"base=ckptA,ckptB routes=ckptC\""
[[ $HOUSES =~ ^[1-9][0-9]*$ ]] || die "HOUSES='$HOUSES' must be a whole number of held-out houses (e.g. 12)"
[[ $EPISODES =~ ^[0-9]+$ ]] || die "EPISODES='$EPISODES' must be a whole number (0 = every episode)"
case $SPLIT in
  val_unseen) key=bench.houses_val_unseen; short=unseen ;;
  val_dev) key=bench.houses_val_dev; short=dev ;;
  *) die "SPLIT='$SPLIT': use val_unseen (the report split) or val_dev (the selection split)" ;;
esac
read -r -a bench_sets <<< "${BENCH_SETS:-}"
read -r -a eval_sets <<< "${EVAL_SETS:-}"
split_sets=()
if (( HOUSES != 3 )) || [[ -n ${BENCH_DIR:-} ]]; then
  BENCH_DIR=${BENCH_DIR:-data/synthetic-$short$HOUSES}
  split_sets=(--set "bench.synthetic_dir=$BENCH_DIR" --set "$key=$HOUSES")
fi
episodes=(); if (( EPISODES > 0 )); then episodes=(--episodes "$EPISODES"); fi

# parse and check every recipe before any work
names=(); groups=()
for spec in $RECIPES; do
  [[ $spec == ?*=?* ]] || die "recipe '$spec' is not NAME=RUN[,RUN...]"
  name=${spec%%=*}
  [[ $name =~ ^[A-Za-z0-9._+-]+$ ]] || die "recipe name '$name': use letters, digits and . _ + -"
  for n in "${names[@]}"; do [[ $n == "$name" ]] && die "recipe '$name' is given twice"; done
  IFS=, read -r -a runs <<< "${spec#*=}"
  for run in "${runs[@]}"; do
    if [[ $run == policy:* ]]; then
      [[ ${run#policy:} =~ ^(random|forward|oracle)$ ]] || die "recipe '$name': '$run': reference policies are policy:random, policy:forward, policy:oracle"
    elif [[ ! -d $run ]]; then
      die "recipe '$name': checkpoint '$run' not found (a checkpoint directory, e.g. runs/x/checkpoints/step-017000)"
    fi
  done
  names+=("$name"); groups+=("${spec#*=}")
done

say() { echo "[report] $*"; }
mkdir -p "$OUT/evals"
settings="split=$SPLIT houses=$HOUSES bench_dir=${BENCH_DIR:-default} episodes=$EPISODES bench_sets=${BENCH_SETS:-} eval_sets=${EVAL_SETS:-}"
if [[ -f $OUT/settings.txt ]]; then
  [[ $(cat "$OUT/settings.txt") == "$settings" ]] || die "$OUT holds evaluations of another setting ($(cat "$OUT/settings.txt")); \
this run asks for ($settings): use another OUT"
else
  echo "$settings" > "$OUT/settings.txt.tmp" && mv "$OUT/settings.txt.tmp" "$OUT/settings.txt"
fi

args=()
for i in "${!names[@]}"; do
  IFS=, read -r -a runs <<< "${groups[$i]}"
  dirs=()
  for run in "${runs[@]}"; do
    tag=$(echo "${run%/}" | sed 's#^policy:#policy-#; s#[^A-Za-z0-9._+-]#_#g')
    ev=$OUT/evals/$tag
    dirs+=("$ev")
    if [[ -f $ev/summary.json ]]; then say "skip: evaluation of $run (done: $ev)"; continue; fi
    if [[ $run == policy:* ]]; then pol=(--policy "${run#policy:}"); else pol=(--checkpoint "$run"); fi
    say "evaluating $run on $SPLIT ($HOUSES houses) -> $ev"
    panovln eval --bench synthetic --split "$SPLIT" "${pol[@]}" --cge --workers "$WORKERS" "${episodes[@]}" \
      "${bench_sets[@]}" "${split_sets[@]}" "${eval_sets[@]}" --out "$ev"
  done
  args+=("${names[$i]}=$(IFS=,; echo "${dirs[*]}")")
done
tmp=$(mktemp -d "$OUT/.report.XXXXXX")  # own folder: a concurrent invocation never sees a half-written table
paired=(); (( ${#names[@]} > 1 )) && paired=(--paired)  # the first recipe − each later one
panovln metrics --seeds "${args[@]}" "${paired[@]}" --format md --out "$tmp" > /dev/null
mv "$tmp/metrics.md" "$OUT/report.md" && rm -rf "$tmp"
say "done: $OUT/report.md (${#names[@]} recipes on $SPLIT, $HOUSES houses)"

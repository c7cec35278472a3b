#!/usr/bin/env bash
# The lever ablation of checkpoints/tiny-synthetic-depth/README.md (issue 14): each lever is ONE change to the
# shipped navigator's recipe (PRESET), trained on the same data with the same 20,000-update schedule,
# evaluated on val_dev (the selection split; never val_unseen) at SELECT_STEPS, and compared with the
# baseline on the same episodes (panovln metrics --paired: difference and its 95% bootstrap interval).
#
#   commands/navigator_levers.sh                           # every lever: ~1.1 h of training each on 2 cores
#   STEPS=40000 SELECT_STEPS="20000 30000 40000" LEVERS=houses commands/navigator_levers.sh
#   LEVERS="baseline curriculum" commands/navigator_levers.sh
#
# Levers (LEVERS; default all, baseline first):
#   baseline     the recipe as shipped (checkpoints/tiny-synthetic-depth is its step 17,000)
#   history10    policy.history_max_frames=10 (the paper's 10 history frames; the tiny recipe keeps 4)
#   progress     policy.progress_head=true train.progress_weight=1.0 (route-progress auxiliary)
#   curriculum   train.curriculum_steps=8000 train.curriculum_start=0.25 (shortest routes first)
#   lr1e2        train.language_lr=1e-2 train.projector_lr=1e-2 (3.3x the preset's 3e-3, the middle of the LR
#                finder's flat region; vision tower and merger stay at 3e-4)
#   houses       bench.houses_train=HOUSES (default 60) in HOUSES_DIR (default data/synthetic-train$HOUSES):
#                more training houses; houses 000-029 and their episodes are the baseline's, so the frame cache
#                serves them, and it rolls out its own recovery data; evaluated on the same val_dev. 60 houses
#                at 20,000 updates: not better (results/levers/houses60.md); with STEPS=40000 it is the "more
#                houses and a longer schedule" run
#   wide         policy.tiny_size.text_hidden=128 (twice the language model's width, 64-dim heads kept: 2 heads);
#                with HOUSES and STEPS it is the capacity run on more data (not measured yet)
#   goalroom     policy.goal_room_head=true train.goal_room_weight=1.0 (auxiliary: "am I inside the instruction's
#                goal room?", labelled on every state from the house sidecar; benchmarks/stop_rooms.py is why)
#   routes       train.data=[synthetic:train, ROUTES_DIR]: the benchmark's training episodes plus decision-centric
#                routes that `panovln build-data` samples in the same training houses (ROUTES_PER_HOUSE per house,
#                template instructions with the decisions named, expert labels): the paper's data composition in
#                miniature. Built once into ROUTES_DIR (default OUT/routes-data) from TRAIN_BENCH's training houses;
#                data.min_branching_density=ROUTES_DENSITY (2.0: at the default 4.0 per 10 m, 1 of 600 candidate
#                routes survives in these small houses, whose random routes have ~2 branching points per 10 m)
#   A+B          two levers at once, e.g. routes+seed43: the routes lever from another initialisation (a
#                lever measured over several seeds is compared with the baseline's seeds by
#                panovln metrics --seeds)
#   seedN        policy.seed=N (e.g. seed44): the recipe as shipped from another initialisation (same data and
#                order) -- not a lever but the recipe's seed-to-seed spread, against which a lever's one-seed
#                difference has to be read (the shipped navigator is seed 42)
#
# Two invocations may share OUT at once (e.g. LEVERS=seed44 and LEVERS=seed45, one core each: give each
# OMP_NUM_THREADS=1, else the two oversubscribe the 2 cores and train ~3x slower): each writes
# only its levers' directories, and OUT/behaviour.md is replaced whole (the last one to finish wins).
#
# Environment: OUT (default runs/levers), PRESET (smoke/train-tiny-depth-pos), STEPS (updates, 20000),
# SELECT_STEPS (checkpoints evaluated, "14000 17000 20000"), WORKERS (eval processes, 2), EPISODES (per
# evaluation, 0 = all 60 of val_dev), BENCH_SETS (--set flags for every call, e.g. another benchmark),
# TRAIN_SETS (training only, e.g. a frame cache: --set train.frame_cache_dir=data/frames-train30), HOUSES and
# HOUSES_DIR (the houses lever; its flags come after BENCH_SETS, so its benchmark wins for its training);
# TRAIN_BENCH (the training benchmark, default data/synthetic-train30 = the preset's), ROUTES_DIR,
# ROUTES_PER_HOUSE (30), ROUTES_DENSITY (2.0) for the routes lever; DEV_HOUSES (val_dev houses, default 3 = the
# benchmark's own 60 episodes) and DEV_DIR (default data/synthetic-devDEV_HOUSES): a larger selection split, the
# same benchmark with more val_dev houses (its first 60 episodes are the default val_dev's; DEV_HOUSES=12 gives
# 240), built on first use -- at 60 episodes the recipe's seeds are indistinguishable (Cochran's Q p = 0.14,
# results/levers/seed-spread.md), so a lever's difference needs more episodes to resolve.
# Output: OUT/NAME (a training run), OUT/NAME/eval-TAG-STEP (TAG = val_dev, or val_devN with DEV_HOUSES=N),
# OUT/NAME/paired[-TAG]-STEP/metrics.md (lever minus baseline), OUT/behaviour[-TAG].md (SR, SPL, stop rate,
# stop precision/recall, collisions of every evaluation).
# Resumable: a finished training (OUT/NAME/final) or evaluation (summary.json) is skipped, an unfinished
# training continues with --resume. The baseline's recovery roll-outs are copied to the other levers (a
# lever that changes what they depend on, e.g. history10, rolls out its own).
set -euo pipefail
OUT=${OUT:-runs/levers}
PRESET=${PRESET:-smoke/train-tiny-depth-pos}
STEPS=${STEPS:-20000}
SELECT_STEPS=${SELECT_STEPS:-"14000 17000 20000"}
WORKERS=${WORKERS:-2}
EPISODES=${EPISODES:-0}
LEVERS=${LEVERS:-"baseline history10 progress curriculum lr1e2 houses"}
HOUSES=${HOUSES:-60}
HOUSES_DIR=${HOUSES_DIR:-data/synthetic-train$HOUSES}
TRAIN_BENCH=${TRAIN_BENCH:-data/synthetic-train30}
ROUTES_DIR=${ROUTES_DIR:-$OUT/routes-data}
ROUTES_PER_HOUSE=${ROUTES_PER_HOUSE:-30}
ROUTES_DENSITY=${ROUTES_DENSITY:-2.0}
read -r -a bench_sets <<< "${BENCH_SETS:-}"
read -r -a train_sets <<< "${TRAIN_SETS:-}"
episodes=(); if (( EPISODES > 0 )); then episodes=(--episodes "$EPISODES"); fi
DEV_HOUSES=${DEV_HOUSES:-3}
[[ $DEV_HOUSES =~ ^[1-9][0-9]*$ ]] || { echo "navigator_levers: DEV_HOUSES='$DEV_HOUSES' must be a whole number of val_dev houses (e.g. 12)" >&2; exit 2; }
dev_sets=(); tag=val_dev; suffix=""
if (( DEV_HOUSES != 3 )); then
  dev_sets=(--set "bench.synthetic_dir=${DEV_DIR:-data/synthetic-dev$DEV_HOUSES}" --set "bench.houses_val_dev=$DEV_HOUSES")
  tag=val_dev$DEV_HOUSES; suffix=-$tag
fi

lever_sets() {  # lever_sets NAME: the --set flags of one lever (A+B: both levers' flags, e.g. routes+seed43)
  if [[ $1 == *+* ]]; then
    local part flags=()
    IFS=+ read -r -a parts <<< "$1"
    for part in "${parts[@]}"; do flags+=("$(lever_sets "$part")") || return 2; done
    echo "${flags[*]}"
    return 0
  fi
  case $1 in
    baseline) ;;
    history10) echo "--set policy.history_max_frames=10" ;;
    progress) echo "--set policy.progress_head=true --set train.progress_weight=1.0" ;;
    curriculum) echo "--set train.curriculum_steps=8000 --set train.curriculum_start=0.25" ;;
    lr1e2) echo "--set train.language_lr=1e-2 --set train.projector_lr=1e-2" ;;
    houses) echo "--set bench.synthetic_dir=$HOUSES_DIR --set bench.houses_train=$HOUSES" ;;
    wide) echo "--set policy.tiny_size.text_hidden=128" ;;
    goalroom) echo "--set policy.goal_room_head=true --set train.goal_room_weight=1.0" ;;
    routes) echo "--set train.data=[synthetic:train,$ROUTES_DIR/episodes/train] --set sim.scenes_dir=$TRAIN_BENCH/scenes" ;;
    seed[0-9]*)
      [[ ${1#seed} =~ ^[0-9]+$ ]] || { echo "navigator_levers: lever '$1': seedN needs a whole number N (e.g. seed44)" >&2; return 2; }
      echo "--set policy.seed=${1#seed}" ;;
    *) echo "navigator_levers: unknown lever '$1' (known: baseline history10 progress curriculum lr1e2 houses wide goalroom routes seedN)" >&2; return 2 ;;
  esac
}

say() { echo "[levers] $*"; }

build_routes() {  # decision-centric routes in the training benchmark's training houses (resumable: build-data is)
  [[ -f $ROUTES_DIR/episodes/train/train.json.gz ]] && { say "skip: routes data (done: $ROUTES_DIR)"; return 0; }
  if [[ ! -f $TRAIN_BENCH/manifest.json ]]; then
    say "building the training benchmark $TRAIN_BENCH (the routes are sampled in its training houses)"
    panovln build-data -c "$PRESET" --synthetic-bench --out "$TRAIN_BENCH" "${bench_sets[@]}"
  fi
  local houses
  houses=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["splits"]["train"]["houses"])' \
    "$TRAIN_BENCH/manifest.json")
  say "routes data: $ROUTES_PER_HOUSE routes in each of the $houses training houses of $TRAIN_BENCH -> $ROUTES_DIR"
  panovln build-data --scenes-dir "$TRAIN_BENCH/scenes" --scenes "$houses" --workers "$WORKERS" \
    --set "data.routes_per_scene=$ROUTES_PER_HOUSE" --set "data.min_branching_density=$ROUTES_DENSITY" \
    --out "$ROUTES_DIR"
  local kept
  kept=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["kept"])' "$ROUTES_DIR/stats.json")
  if (( kept == 0 )); then
    echo "navigator_levers: routes lever: build-data kept no route in $TRAIN_BENCH's training houses ($ROUTES_DIR/stats.json" \
      "says why); lower ROUTES_DENSITY or use larger houses" >&2
    exit 2
  fi
}
mkdir -p "$OUT"
for name in $LEVERS; do lever_sets "$name" > /dev/null; done  # an unknown name fails before any work
evals=()
for name in $LEVERS; do
  dir=$OUT/$name
  read -r -a sets <<< "$(lever_sets "$name")"
  if [[ -d $dir/final ]]; then
    say "skip: training $name (done: $dir/final)"
  else
    mkdir -p "$dir"
    if [[ $name != baseline && -f $OUT/baseline/recovery.rank0.json && ! -f $dir/recovery.rank0.json ]]; then
      cp "$OUT/baseline/recovery.rank0.json" "$dir/"
    fi
    [[ +$name+ == *+routes+* ]] && build_routes
    resume=(); [[ -f $dir/meta.json ]] && resume=(--resume)
    say "training $name: ${sets[*]:-(the recipe as shipped)}"
    panovln train -c "$PRESET" --out "$dir" "${resume[@]}" --set "train.max_steps=$STEPS" \
      "${bench_sets[@]}" "${sets[@]}" "${train_sets[@]}"
  fi
  for st in $SELECT_STEPS; do
    ck=$(printf "%s/checkpoints/step-%06d" "$dir" "$st")
    ev=$dir/eval-$tag-$st
    if [[ -f $ev/summary.json ]]; then say "skip: evaluation $ev (done)"; evals+=("$ev"); continue; fi
    [[ -d $ck ]] || { say "no checkpoint $ck (train.save_every must divide $st)"; exit 2; }
    panovln eval --bench synthetic --split val_dev --checkpoint "$ck" --cge --workers "$WORKERS" "${episodes[@]}" \
      "${bench_sets[@]}" "${dev_sets[@]}" --out "$ev"
    evals+=("$ev")
  done
done
for name in $LEVERS; do
  [[ $name == baseline || ! -d $OUT/baseline ]] && continue
  for st in $SELECT_STEPS; do
    panovln metrics "$OUT/$name/eval-$tag-$st" "$OUT/baseline/eval-$tag-$st" --paired --format md \
      --out "$OUT/$name/paired$suffix-$st" > /dev/null
  done
done
tmp=$(mktemp -d "$OUT/.behaviour.XXXXXX")  # own folder: a concurrent invocation never sees a half-written table
panovln metrics "${evals[@]}" --behaviour --format md --out "$tmp" > /dev/null
mv "$tmp/metrics.md" "$OUT/behaviour$suffix.md" && rmdir "$tmp"
say "done: $OUT/behaviour$suffix.md and OUT/LEVER/paired$suffix-STEP/metrics.md (lever − baseline on $tag)"

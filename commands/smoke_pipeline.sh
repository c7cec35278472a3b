#!/usr/bin/env bash
# The whole pipeline end to end on a CPU with no download (embedded mesh simulator, procedural
# houses, the tiny same-architecture Qwen3.5 policy), one panovln call per step:
#   1. the synthetic benchmark (embedded default)   panovln build-data -c smoke/synthetic-bench
#   2. decision-centric data on a few houses        panovln build-data --mode routes --scenes 2
#   3. train the tiny policy briefly                panovln train -c smoke/train-tiny
#   4. evaluate it with CGE                         panovln eval -c smoke/eval-ablation --cge
#   5. recompute the metrics from the records       panovln metrics
#   6. replay figures                               panovln replay (episode map + strip, uncertainty, turns)
#
#   commands/smoke_pipeline.sh
#   OUT=runs/smoke STEPS=200 TRAIN_EPISODES=40 EPISODES=20 commands/smoke_pipeline.sh
#
# Environment: OUT (default runs/smoke-pipeline), BENCH_DIR (the benchmark, default data/synthetic:
# the one 'panovln eval' builds on first use, reused when current), SCENES / ROUTES (procedural
# houses and routes per house of step 2; default 2 / 3), TRAIN_EPISODES (benchmark train episodes
# used, default 8; all of step 2's are added), STEPS (optimizer steps, default 20), EPISODES
# (val_unseen episodes evaluated, default 4). The numbers measure the plumbing, not the paper: a
# briefly trained tiny model navigates poorly. Re-running continues where it stopped.
set -euo pipefail
OUT=${OUT:-runs/smoke-pipeline}
BENCH_DIR=${BENCH_DIR:-data/synthetic}
bench=(--set "bench.synthetic_dir=$BENCH_DIR")

# 1. synthetic benchmark: procedural houses + VLN-CE episodes (train / val_seen / val_unseen)
panovln build-data -c smoke/synthetic-bench "${bench[@]}" --out "$BENCH_DIR"

# 2. decision-centric routes, template instructions (+ verification), training states
panovln build-data --mode routes -c base/cpu --scenes "${SCENES:-2}" --workers 1 --generator template \
  --set "data.routes_per_scene=${ROUTES:-3}" --set data.baseline_routes_per_scene=2 --out "$OUT/data"

# 3. train the tiny policy on part of the benchmark's train split plus all routes of step 2
if [[ ! -d "$OUT/train/final" ]]; then
  # smoke/train-tiny trains on a 30-house benchmark; these keys keep the default benchmark's settings
  panovln train -c smoke/train-tiny "${bench[@]}" --set bench.houses_train=6 --set bench.episodes_per_house=20 \
    --set bench.val_seen_per_house=4 --set bench.val_unseen_per_house=null --set bench.houses_val_dev=3 \
    --out "$OUT/train" --resume --max-steps "${STEPS:-20}" \
    --set "train.data=[synthetic:train@${TRAIN_EPISODES:-8}, $OUT/data/episodes/train]" \
    --set "sim.scenes_dir=$OUT/data/scenes" --set train.save_every=10
fi

# 4. evaluate the trained checkpoint on val_unseen with confidence-guided execution
panovln eval -c smoke/eval-ablation "${bench[@]}" --checkpoint "$OUT/train/final" --cge \
  --episodes "${EPISODES:-4}" --out "$OUT/eval"

# 5. metrics recomputed from the records alone (must agree with the run-time values)
panovln metrics "$OUT/eval" --strict --format json --out "$OUT/eval" > /dev/null
panovln metrics "$OUT/eval" --strict

# 6. figures: the first episode (top-down map + panorama strip + case figure), uncertainty per
#    sequence position, turn angles of the built routes and of the benchmark's reference paths
first=$(head -n 1 "$OUT/eval/episodes.jsonl" | grep -o '"episode_id": *"[^"]*"' | sed 's/.*"\([^"]*\)"$/\1/')
panovln replay "$OUT/eval" --episode "$first" --out "$OUT/figures/episode-$first"
panovln replay --plot uncertainty "$OUT/eval" --out "$OUT/figures"
panovln replay --plot turns "$OUT/data/stats.json" "$BENCH_DIR/episodes/train/train.json.gz" --out "$OUT/figures"
echo "smoke pipeline done: $OUT (eval run $OUT/eval, figures $OUT/figures)"

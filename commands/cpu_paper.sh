#!/usr/bin/env bash
# The paper in miniature: the CPU-scale counterpart of each results table and figure, trained and
# evaluated on the embedded simulator (procedural houses, the tiny random-init policies), each table's
# rows next to the paper's (panovln metrics --compare) in OUT/TABLE/metrics.{md,json}.
#
#   commands/cpu_paper.sh                                   # every table, ~16 h on a 2-core machine
#   ROWS="cge-ablation action-uncertainty" commands/cpu_paper.sh    # eval-only tables, ~25 min
#   STEPS=2 EPISODES=2 OUT=/tmp/cpu commands/cpu_paper.sh   # the plumbing (see tests/commands)
#
# Tables (ROWS; default all, in this order):
#   cge-ablation         CGE vs fixed k (FIXED_KS) vs random 1-18, evaluation only, CHECKPOINT (paired: CGE − row)
#   horizon              ERP vs perspective at H in HORIZONS, equal visual-token budget, random starts, fixed 6
#   sampling             random starts vs decision-centric, H=18 ERP, the same sample count, fixed 6
#   geometry-encoder     none vs simulator depth vs the pretrained, frozen tiny PanoVGGT (CGE)
#   data-composition     benchmark train split; + DAgger; + build-data routes (CGE)
#   backbone             tiny Qwen3.5, Qwen3-VL, Qwen2.5-VL at the same tiny_size and token budget (CGE)
#   data-scale           training-set sizes SCALES of the benchmark train split (figure; CGE)
#   realworld-efficiency the simulated robot, injected network + inference delay: sync/async x CGE/fixed-k
#   action-uncertainty   mean u per sequence position (figure) of the cge-ablation CGE run
#
# CPU budget per table (defaults: STEPS=6,000, all 60 episodes of a split, WORKERS=2, OMP_NUM_THREADS=1).
# Measured rates on the 2-core development machine: smoke/train-tiny 6,000 updates ~30 min; the
# recovery presets (train-tiny-depth-pos ...) 3.6-3.9 updates/s idle, i.e. ~27 min per 6,000, plus ~17 min
# of recovery roll-outs per run and a one-off ~45 min to render their frame cache (FRAMES, shared by
# every row); a DAgger round ~12 min of roll-outs + DAGGER_STEPS=3,000 updates ~14 min; one evaluation
# of 60 episodes 1-3 min with the shipped checkpoint, budgeted 5 min for 6,000-update policies (weaker
# ones wander up to eval.max_steps). build-data and the robot trials are estimates, not measurements.
# The robot trials' ~1.5 min assume a robot policy that stops: the default ROBOT_CHECKPOINT is the shipped depth
# navigator reading the range its ROBOT_RANGE network predicts from RGB (it stops in 92-95% of episodes,
# results/levers/rgb-range.md); the older RGB-only tiny-synthetic stops in 15%, so with it most trials run to
# robot.max_calls (200 calls x ~3 s of delay + motion, ~10 min), i.e. ~7 h for the table, not 1 h.
#
#   | table                | trainings (reused)                 | evaluations             | budget  |
#   |----------------------|------------------------------------|-------------------------|---------|
#   | cge-ablation         | 0 (shipped checkpoint)             | 9 x 2-3 min             |  0.4 h  |
#   | horizon              | 8 x 30 min                         | 16 x 5 min (SPLIT+rep.) |  5.3 h  |
#   | sampling             | 1 x 30 min (random = horizon H=18) | 1 x 5 min (+1 reused)   |  0.6 h  |
#   | geometry-encoder     | 3 x 44 min + 45 min frame cache    | 3 x 5 min               |  3.2 h  |
#   | data-composition     | 1 x 44 min + 2 DAgger x 26 min     | 3 x 5 min               |  2.2 h  |
#   |                      | + build-data ~15 min (est.)        |                         |         |
#   | backbone             | 2 x ~50 min (Qwen3.5 = geom/depth) | 2 x 5 min               |  1.8 h  |
#   | data-scale           | 2 x ~40 min (900 = geom/depth)     | 2 x 5 min               |  1.5 h  |
#   | realworld-efficiency | 0 (ROBOT_CHECKPOINT)               | 4 x 10 trials x ~1.5 min|  1.0 h  |
#   | action-uncertainty   | 0                                  | 0 (a plot, seconds)     |  0.0 h  |
#   | total                |                                    |                         | ~16 h   |
#
# ~16 hours of wall time on the 2-core machine, i.e. at most ~32 CPU core-hours (training uses one
# core, evaluation WORKERS=2); the robot trials mostly wait (simulated motion, injected delays).
#
# Environment: OUT (default results/cpu/runs), STEPS (updates per trained row, default 6000), EPISODES
# (episodes per evaluation, 0 = the whole split), SPLIT (selection split, default val_dev: only the
# horizon table selects something, its best H per observation), REPORT_SPLIT (default val_unseen: every
# row is reported there; no row picks a checkpoint, each is its final one), WORKERS (eval processes,
# default 2), ROWS (tables to run), CHECKPOINT (default checkpoints/tiny-synthetic-depth, selected on
# val_dev by commands/train_navigator.sh), ROBOT_CHECKPOINT (default the same checkpoint: the robot sends
# RGB only, so it reads the range ROBOT_RANGE predicts from RGB, policy.geometry.range_from_rgb; default
# checkpoints/panovggt-tiny-depth/panovggt-tiny-depth.safetensors, empty = none, e.g. for an RGB policy), FIXED_KS, HORIZONS, SCALES, DAGGER_STEPS,
# DAGGER_EPISODES, DAGGER_BETA, DAGGER_LR, ROUTE_SCENES / ROUTES_PER_SCENE (build-data), FRAMES (frame
# cache, default OUT/frames), BENCH_DIR (the evaluation benchmark, default data/synthetic), BENCH_SETS
# (--set flags for every train/eval/robot call, e.g. a tiny benchmark), TRAIN_SETS / EVAL_SETS (--set
# flags of training / evaluation only), ROBOT_TRIALS (episodes per robot setting, default 10),
# ROBOT_K (fixed k of the robot, default 4), NETWORK_DELAY_S (0.272, the paper's mean), INFERENCE_DELAY_S
# (0.8: the paper's Latency 1.08 s minus the network), ROBOT_SETS, PORT (default 8765).
# Resumable: a training whose OUT/models/NAME/recipe-trained exists (or DAgger round's dagger-r1/final)
# is skipped, an unfinished one continues with --resume; an evaluation with summary.json is skipped,
# an unfinished one continues (finished episodes are kept); a robot trial whose TRIAL.jsonl ends with its end
# event is skipped, an interrupted one is moved to OUT/realworld-efficiency/interrupted/ and run again.
# Metrics are recomputed each time (seconds). Every skip prints "skip: ...".
set -euo pipefail
OUT=${OUT:-results/cpu/runs}
STEPS=${STEPS:-6000}
EPISODES=${EPISODES:-0}
SPLIT=${SPLIT:-val_dev}
REPORT_SPLIT=${REPORT_SPLIT:-val_unseen}
WORKERS=${WORKERS:-2}
ALL_TABLES="cge-ablation horizon sampling geometry-encoder data-composition backbone data-scale realworld-efficiency action-uncertainty"
ROWS=${ROWS:-$ALL_TABLES}
CHECKPOINT=${CHECKPOINT:-checkpoints/tiny-synthetic-depth}
ROBOT_CHECKPOINT=${ROBOT_CHECKPOINT:-checkpoints/tiny-synthetic-depth}
ROBOT_RANGE=${ROBOT_RANGE-checkpoints/panovggt-tiny-depth/panovggt-tiny-depth.safetensors}
FIXED_KS=${FIXED_KS:-"1 2 4 6 8 12 18"}
HORIZONS=${HORIZONS:-"1 4 8 18"}
SCALES=${SCALES:-"300 600 900"}
FULL_SCALE=${FULL_SCALE:-900}  # episodes of the benchmark train split (30 houses x 30): that row reuses geom-depth
DAGGER_STEPS=${DAGGER_STEPS:-3000}
DAGGER_EPISODES=${DAGGER_EPISODES:-300}
DAGGER_BETA=${DAGGER_BETA:-0.3}
DAGGER_LR=${DAGGER_LR:-1e-3}
ROUTE_SCENES=${ROUTE_SCENES:-24}
ROUTES_PER_SCENE=${ROUTES_PER_SCENE:-12}
FRAMES=${FRAMES:-$OUT/frames}
BENCH_DIR=${BENCH_DIR:-data/synthetic}
ROBOT_TRIALS=${ROBOT_TRIALS:-10}
ROBOT_K=${ROBOT_K:-4}
NETWORK_DELAY_S=${NETWORK_DELAY_S:-0.272}
INFERENCE_DELAY_S=${INFERENCE_DELAY_S:-0.8}
PORT=${PORT:-8765}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
read -r -a bench_sets <<< "${BENCH_SETS:-}"
read -r -a train_sets <<< "${TRAIN_SETS:-}"
read -r -a eval_sets <<< "${EVAL_SETS:-}"
read -r -a robot_sets <<< "${ROBOT_SETS:-}"
if [[ -n $ROBOT_RANGE ]]; then robot_sets=(--set "policy.geometry.range_from_rgb=$ROBOT_RANGE" "${robot_sets[@]}"); fi
episodes=(); if (( EPISODES > 0 )); then episodes=(--episodes "$EPISODES"); fi
FULL=smoke/train-tiny-depth-pos  # the shipped navigator's recipe: the "full model" of the CPU tables

say() { echo "[cpu_paper] $*"; }
note() {  # note TABLE TEXT: printed, and kept in OUT/TABLE/notes.md for the report
  say "$1: $2"
  echo "- $2" >> "$OUT/$1/notes.md"
}
start_table() { mkdir -p "$OUT/$1"; : > "$OUT/$1/notes.md"; say "== table $1"; }

# train_model NAME PRESET [panovln train flags...]: OUT/models/NAME, STEPS updates
train_model() {
  local name=$1 preset=$2 dir=$OUT/models/$1
  shift 2
  if [[ -f $dir/recipe-trained ]]; then say "skip: training $name (done: $dir/final)"; return; fi
  say "train $name: $preset, $STEPS updates"
  panovln train -c "$preset" --out "$dir" --resume --max-steps "$STEPS" --set "train.frame_cache_dir=$FRAMES" \
    "${bench_sets[@]}" "${train_sets[@]}" "$@"
  touch "$dir/recipe-trained"
}

# dagger_model NAME PRESET [flags...]: one DAgger round from OUT/models/NAME/final (the same flags)
dagger_model() {
  local name=$1 preset=$2 dir=$OUT/models/$1 lr10
  shift 2
  if [[ -d $dir/dagger-r1/final ]]; then say "skip: DAgger round of $name (done: $dir/dagger-r1/final)"; return; fi
  say "DAgger round of $name: $DAGGER_EPISODES roll-outs, beta $DAGGER_BETA, $DAGGER_STEPS updates"
  lr10=$(python -c "print($DAGGER_LR / 10)")
  panovln train -c "$preset" --out "$dir" --resume --dagger 1 --set "train.frame_cache_dir=$FRAMES" \
    --set "train.max_steps=$DAGGER_STEPS" --set "train.dagger_episodes=$DAGGER_EPISODES" \
    --set "train.dagger_beta=[$DAGGER_BETA]" --set "train.language_lr=$DAGGER_LR" --set "train.projector_lr=$DAGGER_LR" \
    --set "train.vision_lr=$lr10" --set "train.merger_lr=$lr10" "${bench_sets[@]}" "${train_sets[@]}" "$@"
}

# evaluate RUN CHECKPOINT SPLIT [panovln eval flags...]
evaluate() {
  local run=$1 ck=$2 split=$3
  shift 3
  if [[ -f $run/summary.json ]]; then say "skip: evaluation $run (done)"; return; fi
  say "evaluate $run: $ck on $split $*"
  panovln eval --bench synthetic --split "$split" --checkpoint "$ck" --workers "$WORKERS" "${episodes[@]}" \
    "${bench_sets[@]}" "${eval_sets[@]}" --out "$run" "$@"
}

# table_metrics TABLE [metrics flags...] -- RUN...: OUT/TABLE/metrics.md + metrics.json
table_metrics() {
  local table=$1 flags=()
  shift
  while [[ $# -gt 0 && $1 != "--" ]]; do flags+=("$1"); shift; done
  shift
  panovln metrics "$@" "${flags[@]}" --format json --out "$OUT/$table" > /dev/null
  panovln metrics "$@" "${flags[@]}" --format md --out "$OUT/$table"
}

visual_tokens() {  # visual_tokens PRESET: merged vision tokens per call (current + history), as the policy sees them
  python - "$1" <<'PY'
import sys
from transformers.models.qwen2_vl.image_processing_pil_qwen2_vl import smart_resize
from panovln_cli import erp
from panovln_cli.config import load_config
from panovln_cli.policy.backbone import spec_for
p = load_config(sys.argv[1]).config.policy
f, persp = spec_for(p.backbone).factor, p.observation == "perspective"
def tokens(w, h):
    if not persp:
        h -= 2 * erp.pole_crop_rows(h, p.pole_crop_deg)
    rh, rw = smart_resize(h, w, f, p.image_min_pixels, p.image_max_pixels)
    return (rh // f) * (rw // f)
cur = tokens(*(p.perspective_current_size if persp else p.current_erp_size))
hist = tokens(*(p.perspective_history_size if persp else p.history_erp_size))
print(f"{sys.argv[1]} ({p.backbone}, {p.observation}): {cur} current + {p.history_max_frames} x {hist} history "
      f"= {cur + p.history_max_frames * hist} visual tokens per call")
PY
}

# ---------------------------------------------------------------- tables
table_cge_ablation() {
  local t=cge-ablation d=$OUT/cge-ablation runs=() k
  start_table $t
  note $t "evaluation only: $CHECKPOINT on $REPORT_SPLIT (selected on val_dev, so $REPORT_SPLIT is unseen by the selection); rows fixed $FIXED_KS, random 1-18, CGE (B = 1.2, E_min = 4)"
  note $t "the paper's checkpoint is geometry-free; ours reads simulator depth (the only CPU checkpoint that navigates); fixed-k rows outside the paper's 1/6/12/18 have no paper row and follow the table"
  evaluate "$d/cge" "$CHECKPOINT" "$REPORT_SPLIT" --cge
  runs+=("$d/cge")
  for k in $FIXED_KS; do evaluate "$d/fixed-$k" "$CHECKPOINT" "$REPORT_SPLIT" --fixed "$k"; runs+=("$d/fixed-$k"); done
  evaluate "$d/random" "$CHECKPOINT" "$REPORT_SPLIT" --random --set cge.random_max=18
  runs+=("$d/random")
  table_metrics $t --compare cge-ablation --paired -- "${runs[@]}"  # paired: CGE minus each row
}

table_horizon() {
  local t=horizon d=$OUT/horizon obs preset h name runs=() sel=()
  start_table $t
  note $t "random-start sampling, geometry-free, $STEPS updates each, six actions per call at evaluation; the paper has H in {1,2,4,8,12,18,24}, here H in {$HORIZONS}"
  for preset in smoke/train-tiny smoke/train-tiny-perspective; do note $t "budget: $(visual_tokens $preset)"; done
  note $t "the paper prints no values for this figure (only the H=18 ERP point = sampling/random), so the rows sit under no paper row; the best H per observation is chosen on $SPLIT and read on $REPORT_SPLIT"
  for obs in erp perspective; do
    preset=smoke/train-tiny; [[ $obs == perspective ]] && preset=smoke/train-tiny-perspective
    for h in $HORIZONS; do
      name=horizon-$obs-h$h
      train_model "$name" "$preset" --horizon "$h" --sampling random
      evaluate "$d/$obs-h$h-$SPLIT" "$OUT/models/$name/final" "$SPLIT" --fixed 6
      evaluate "$d/$obs-h$h" "$OUT/models/$name/final" "$REPORT_SPLIT" --fixed 6
      sel+=("$d/$obs-h$h-$SPLIT"); runs+=("$d/$obs-h$h")
    done
  done
  table_metrics $t --no-ci -- "${sel[@]}" > /dev/null
  mv "$OUT/$t/metrics.json" "$OUT/$t/select-$SPLIT.json"; mv "$OUT/$t/metrics.md" "$OUT/$t/select-$SPLIT.md"
  python - "$OUT/$t/select-$SPLIT.json" "$SPLIT" <<'PY' | while read -r line; do note $t "$line"; done
import json, sys
runs = json.load(open(sys.argv[1]))["runs"]
for obs in ("erp", "perspective"):
    mine = [r for r in runs if r["run"].rstrip("/").split("/")[-1].startswith(obs + "-")]
    if mine:
        best = max(mine, key=lambda r: (r["SR"], r["SPL"]))
        print(f"{obs}: best H on {sys.argv[2]} = {best['run'].rstrip('/').split('/')[-1].split('-')[1][1:]} (SR {best['SR']:.1f}, SPL {best['SPL']:.1f})")
PY
  table_metrics $t -- "${runs[@]}"
}

table_sampling() {
  local t=sampling d=$OUT/sampling rand=$OUT/horizon/erp-h18
  start_table $t
  note $t "H=18 ERP, geometry-free, $STEPS updates, six actions per call; the random row is the horizon table's erp-h18 (as in the paper); the same number of updates x batch = samples seen"
  train_model horizon-erp-h18 smoke/train-tiny --horizon 18 --sampling random
  train_model sampling-decision smoke/train-tiny --horizon 18 --sampling decision
  [[ -f $rand/summary.json ]] || rand=$d/random
  evaluate "$rand" "$OUT/models/horizon-erp-h18/final" "$REPORT_SPLIT" --fixed 6
  evaluate "$d/decision" "$OUT/models/sampling-decision/final" "$REPORT_SPLIT" --fixed 6
  table_metrics $t --compare sampling --row decision --row random --paired -- "$d/decision" "$rand"
}

table_geometry_encoder() {
  local t=geometry-encoder d=$OUT/geometry-encoder slow=(--set train.vision_lr=3e-4 --set train.merger_lr=3e-4)
  start_table $t
  note $t "recovery data + the shipped recipe's 1:10 vision:language rate for all three rows, $STEPS updates, CGE; 'depth' = simulator range (an upper bound, no paper row), 'panovggt' = the pretrained, frozen tiny PanoVGGT from RGB"
  note $t "not at CPU scale: UniK3D, DA², DAP (hub weights of full-size encoders; no tiny pretrained counterpart) - rows not run"
  train_model geom-none smoke/train-tiny-recovery "${slow[@]}"
  train_model geom-depth "$FULL"
  train_model geom-panovggt smoke/train-tiny-panovggt "${slow[@]}"
  evaluate "$d/none" "$OUT/models/geom-none/final" "$REPORT_SPLIT" --cge
  evaluate "$d/depth" "$OUT/models/geom-depth/final" "$REPORT_SPLIT" --cge
  evaluate "$d/panovggt" "$OUT/models/geom-panovggt/final" "$REPORT_SPLIT" --cge
  # no --row: 'depth' has no paper row (--row names one per run), so the paper's rows come first, ours after
  table_metrics $t --compare geometry-encoder --paired -- "$d/panovggt" "$d/none" "$d/depth"
}

table_data_composition() {
  local t=data-composition d=$OUT/data-composition routes=$OUT/data-composition/routes
  start_table $t
  note $t "R2R-CE + RxR-CE -> the synthetic benchmark's train split; PanoVLN data -> build-data routes ($ROUTE_SCENES procedural houses x $ROUTES_PER_SCENE, template instructions); $FULL, $STEPS updates + one DAgger round ($DAGGER_STEPS updates), CGE"
  if [[ -f $routes/stats.json ]]; then say "skip: build-data routes (done: $routes)"; else
    panovln build-data --mode routes -c base/cpu --scenes "$ROUTE_SCENES" --workers "$WORKERS" --generator template \
      --set "data.routes_per_scene=$ROUTES_PER_SCENE" --set data.baseline_routes_per_scene=2 --out "$routes"
  fi
  local with_routes=(--set "train.data=[synthetic:train, $routes/episodes/train]" --set "sim.scenes_dir=$routes/scenes")
  train_model geom-depth "$FULL"  # = row "benchmark train split" (geometry-encoder/depth)
  dagger_model geom-depth "$FULL"
  train_model routes-depth "$FULL" "${with_routes[@]}"
  dagger_model routes-depth "$FULL" "${with_routes[@]}"
  evaluate "$d/vlnce" "$OUT/models/geom-depth/final" "$REPORT_SPLIT" --cge
  evaluate "$d/vlnce-dagger" "$OUT/models/geom-depth/dagger-r1/final" "$REPORT_SPLIT" --cge
  evaluate "$d/vlnce-dagger-panovln" "$OUT/models/routes-depth/dagger-r1/final" "$REPORT_SPLIT" --cge
  table_metrics $t --compare data-composition --row vlnce-dagger-panovln --row vlnce --row vlnce-dagger --paired -- \
    "$d/vlnce-dagger-panovln" "$d/vlnce" "$d/vlnce-dagger"
}

table_backbone() {
  local t=backbone d=$OUT/backbone
  start_table $t
  note $t "tiny random-init backbones, the same tiny_size (text 64 x 2 layers, vision 64 x 1), $FULL, $STEPS updates, CGE; no pretrained weights at this scale, so the paper's 4B/7B gap is not what is measured"
  for p in "$FULL" "$FULL-qwen3-vl" "$FULL-qwen2.5-vl"; do note $t "budget: $(visual_tokens "$p")"; done
  train_model geom-depth "$FULL"  # = Qwen3.5 (geometry-encoder/depth)
  train_model backbone-qwen3-vl "$FULL-qwen3-vl"
  train_model backbone-qwen2.5-vl "$FULL-qwen2.5-vl"
  evaluate "$d/qwen3.5" "$OUT/models/geom-depth/final" "$REPORT_SPLIT" --cge
  evaluate "$d/qwen3-vl" "$OUT/models/backbone-qwen3-vl/final" "$REPORT_SPLIT" --cge
  evaluate "$d/qwen2.5-vl" "$OUT/models/backbone-qwen2.5-vl/final" "$REPORT_SPLIT" --cge
  table_metrics $t --compare backbone --row qwen3.5-4b --row qwen3-vl-4b --row qwen2.5-vl-7b --paired -- \
    "$d/qwen3.5" "$d/qwen3-vl" "$d/qwen2.5-vl"
}

table_data_scale() {
  local t=data-scale d=$OUT/data-scale n runs=() ck
  start_table $t
  note $t "one source (the benchmark train split at N = $SCALES episodes, drawn with train.seed), $FULL, $STEPS updates, no DAgger, CGE; the paper's ScaleVLN / ScaleVLN-rewrite series need external R2R-style data: not at CPU scale"
  note $t "the paper prints no values for this figure: no --compare; plot in $d/figure"
  for n in $SCALES; do
    if [[ $n == "$FULL_SCALE" ]]; then
      train_model geom-depth "$FULL"; ck=$OUT/models/geom-depth/final  # the whole split = geometry-encoder/depth
    else
      train_model "scale-$n" "$FULL" --set "train.data=[synthetic:train@$n]"; ck=$OUT/models/scale-$n/final
    fi
    evaluate "$d/synthetic-$n" "$ck" "$REPORT_SPLIT" --cge --set "replay.train_size=$n" --set replay.data_source=synthetic
    runs+=("$d/synthetic-$n")
  done
  table_metrics $t -- "${runs[@]}"
  panovln replay --plot data-scale "${runs[@]}" --metric SR --out "$d/figure"
}

# shellcheck source=commands/_server.sh
source "$(dirname "${BASH_SOURCE[0]}")/_server.sh"  # wait_for_port, trial_done, set_aside_trial

table_realworld_efficiency() {
  local t=realworld-efficiency d=$OUT/realworld-efficiency setting mode strat ep dir pid logs=() delay eps=()
  start_table $t
  delay=$(python -c "print($NETWORK_DELAY_S + $INFERENCE_DELAY_S)")
  note $t "simulated robot (camera 1.5 m, tables/realworld/sim-rehearsal; the policy was trained at the simulator's 1.25 m), $ROBOT_CHECKPOINT on RGB only${ROBOT_RANGE:+ (range predicted by $ROBOT_RANGE)}, $ROBOT_TRIALS $REPORT_SPLIT episodes per setting"
  note $t "each request is delayed by $delay s: the paper's 272 ms network overhead ($NETWORK_DELAY_S) + $INFERENCE_DELAY_S s emulated inference (paper Latency 1.08 s - network), injected by the client (robot.sim_network_delay_s, half each way); the tiny model's own CPU time comes on top"
  note $t "not at CPU scale: the other methods' rows (NaVid, NaVILA, StreamVLN, JanusVLN) and the Go2 itself; SR/NE per setting come from $d/all"
  mapfile -t eps < <(python - "$BENCH_DIR/episodes/$REPORT_SPLIT/$REPORT_SPLIT.json.gz" "$ROBOT_TRIALS" <<'PY'
import gzip, json, sys
for e in json.load(gzip.open(sys.argv[1]))["episodes"][: int(sys.argv[2])]:
    print(e["episode_id"])
PY
  )
  for setting in sync-cge async-cge sync-fixed-$ROBOT_K async-fixed-$ROBOT_K; do
    mode=--sync; [[ $setting == async-* ]] && mode=--async
    strat=(--set cge.strategy=cge); [[ $setting == *fixed* ]] && strat=(--set cge.strategy=fixed --set "cge.fixed_k=$ROBOT_K")
    pid=
    for ep in "${eps[@]}"; do
      dir=$d/$setting/$ep
      if trial_done "$dir"; then say "skip: robot trial $dir (done)"; continue; fi
      set_aside_trial "$dir" "$d/interrupted/$setting"
      if [[ -z $pid ]]; then  # one server per setting (the strategy is the server's); a session per trial
        panovln serve-robot --server -c tables/realworld/sim-rehearsal --checkpoint "$ROBOT_CHECKPOINT" --port "$PORT" \
          "${strat[@]}" "${bench_sets[@]}" "${robot_sets[@]}" &
        pid=$!
        trap 'kill "$pid" 2>/dev/null || true' EXIT
        wait_for_port "$PORT" "$pid"
      fi
      say "robot trial $setting, episode $ep"
      panovln serve-robot --sim -c tables/realworld/sim-rehearsal --episode "$ep" --server-url "http://127.0.0.1:$PORT" \
        "$mode" --setting "$setting" --set "robot.sim_network_delay_s=$delay" "${bench_sets[@]}" "${robot_sets[@]}" \
        --out "$dir"
    done
    if [[ -n $pid ]]; then
      kill "$pid" 2>/dev/null || true
      wait "$pid" 2>/dev/null || true
      trap - EXIT
    fi
    panovln metrics --realworld "$d/$setting"/*/TRIAL.jsonl --compare realworld-efficiency --row panovln \
      --format json --out "$d/$setting" > /dev/null
    panovln metrics --realworld "$d/$setting"/*/TRIAL.jsonl --compare realworld-efficiency --row panovln \
      --format md --out "$d/$setting"
    logs+=("$d/$setting"/*/TRIAL.jsonl)
  done
  mkdir -p "$d/all"
  panovln metrics --realworld "${logs[@]}" --format json --out "$d/all" > /dev/null
  panovln metrics --realworld "${logs[@]}" --format md --out "$d/all"
  python - "$d" sync-cge async-cge "sync-fixed-$ROBOT_K" "async-fixed-$ROBOT_K" <<'PY'
import json, sys
from pathlib import Path
d = Path(sys.argv[1])
doc = {s: json.loads((d / s / "metrics.json").read_text()) for s in sys.argv[2:]}
doc["all"] = json.loads((d / "all" / "metrics.json").read_text())
(d / "metrics.json").write_text(json.dumps(doc, indent=2) + "\n")
md = [f"## {s}\n\n" + (d / s / "metrics.md").read_text() for s in sys.argv[2:]]
md.append("## SR / NE per setting (all trials)\n\n" + (d / "all" / "metrics.md").read_text())
(d / "metrics.md").write_text("\n".join(md))
PY
}

table_action_uncertainty() {
  local t=action-uncertainty run=$OUT/cge-ablation/cge
  start_table $t
  note $t "mean u per sequence position over all policy calls of $run ($CHECKPOINT, CGE, $REPORT_SPLIT); the paper prints no values"
  evaluate "$run" "$CHECKPOINT" "$REPORT_SPLIT" --cge
  panovln replay --plot uncertainty "$run" --out "$OUT/$t"
  table_metrics $t --no-ci -- "$run" > /dev/null
}

mkdir -p "$OUT"
if [[ -n ${BENCH_SETS:-} || ! -f $BENCH_DIR/manifest.json ]]; then  # reused when current
  panovln build-data -c smoke/synthetic-bench --set "bench.synthetic_dir=$BENCH_DIR" "${bench_sets[@]}" --out "$BENCH_DIR"
fi
for table in $ROWS; do
  case $table in
    cge-ablation) table_cge_ablation ;;
    horizon) table_horizon ;;
    sampling) table_sampling ;;
    geometry-encoder) table_geometry_encoder ;;
    data-composition) table_data_composition ;;
    backbone) table_backbone ;;
    data-scale) table_data_scale ;;
    realworld-efficiency) table_realworld_efficiency ;;
    action-uncertainty) table_action_uncertainty ;;
    main) say "main: not at CPU scale (other methods' published R2R-CE / RxR-CE numbers); see commands/table_main.sh" ;;
    *) echo "unknown table '$table' (one of: $ALL_TABLES)" >&2; exit 2 ;;
  esac
done
say "done: $OUT (one metrics.md + metrics.json + notes.md per table under $OUT/TABLE)"

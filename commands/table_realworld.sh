#!/usr/bin/env bash
# Paper Table "Real-world execution efficiency" (Time, Speed, Wait, Pauses, Calls, Latency; trial
# means) and Figure "Real-world navigation performance" (SR / NE per setting: Hallway, Office,
# Campus, 20 instruction-route pairs each), PanoVLN on a Unitree Go2 with an Insta360 X-series
# camera 1.5 m above ground, synchronous execution, the policy on a remote GPU.
#
#   commands/table_realworld.sh server [flags]        # on the GPU host: serve the PanoVLN checkpoint
#   SERVER_URL=http://GPU:8765 commands/table_realworld.sh trials TRIALS.tsv [flags]   # on the robot
#   commands/table_realworld.sh table                 # the table + per-setting SR/NE from OUT/*/TRIAL.jsonl
#   commands/table_realworld.sh rehearsal             # CPU: simulated robot on synthetic episodes
#
# TRIALS.tsv has one trial per line, "SETTING<TAB>INSTRUCTION" (SETTING: Hallway, Office or Campus);
# lines starting with # are skipped. The setting goes to the preset tables/realworld/go2 as --setting
# (robot.setting Hallway, Office or Campus, whatever its case in TRIALS.tsv). Each trial writes
# OUT/SETTING-K/TRIAL.jsonl (DESIGN §4.4); a finished trial (its log ends with the end event) is skipped,
# so an interrupted session continues with the next pair; a trial cut off midway is moved to
# OUT/interrupted/ (kept, never counted) and run again. At the end of each trial the operator answers success and
# the final distance to the goal (SR / NE).
# The server token is read from $PANOVLN_TOKEN on both sides (robot.token_env). The checkpoint is the
# placeholder checkpoints/panovln-qwen3.5-4b (or pass --checkpoint DIR to 'server').
# Rehearsal: EPISODES (default: three synthetic val_unseen ids), POLICY (default oracle, bound to
# each episode; CHECKPOINT=DIR serves a trained model instead), PORT (default 8765); the paper's mean
# network overhead (272 ms per call) is added to every request. Rehearsal numbers are not the paper's.
set -euo pipefail
OUT=${OUT:-runs/realworld}
mode=${1:-}
if [[ $# -gt 0 ]]; then shift; fi

table() {
  local logs=()
  mapfile -t logs < <(ls "$OUT"/*/TRIAL.jsonl 2>/dev/null || true)
  if [[ ${#logs[@]} -eq 0 ]]; then
    echo "no trial logs under $OUT/*/TRIAL.jsonl" >&2
    exit 2
  fi
  panovln metrics --realworld "${logs[@]}" --format json --out "$OUT" > /dev/null
  panovln metrics --realworld "${logs[@]}" --format latex --out "$OUT" > /dev/null
  panovln metrics --realworld "${logs[@]}" --out "$OUT"
}

# shellcheck source=commands/_server.sh
source "$(dirname "${BASH_SOURCE[0]}")/_server.sh"  # wait_for_port

case $mode in
  server)
    exec panovln serve-robot --server -c tables/realworld/server "$@"
    ;;
  trials)
    trials=${1:?usage: commands/table_realworld.sh trials TRIALS.tsv [flags]}
    shift
    url=(); if [[ -n "${SERVER_URL:-}" ]]; then url=(--server-url "$SERVER_URL"); fi
    declare -A count=()
    while IFS=$'\t' read -r -u 3 setting instruction || [[ -n "${setting:-}" ]]; do
      [[ -z "${setting// /}" || $setting == \#* ]] && continue
      key=$(echo "$setting" | tr '[:upper:]' '[:lower:]')
      case $key in
        hallway) name=Hallway ;; office) name=Office ;; campus) name=Campus ;;
        *) echo "unknown setting '$setting' in $trials" >&2; exit 2 ;;
      esac
      count[$key]=$(( ${count[$key]:-0} + 1 ))
      dir="$OUT/$setting-$(printf '%02d' "${count[$key]}")"
      if trial_done "$dir"; then continue; fi
      set_aside_trial "$dir" "$OUT/interrupted"
      panovln serve-robot --go2 -c tables/realworld/go2 --setting "$name" "${url[@]}" --instruction "$instruction" \
        --out "$dir" "$@"
    done 3< "$trials"
    table
    ;;
  table)
    table
    ;;
  rehearsal)
    port=${PORT:-8765}
    read -r -a episodes <<< "${EPISODES:-145 146 147}"
    for ep in "${episodes[@]}"; do
      dir="$OUT/Simulated-$ep"
      if trial_done "$dir"; then continue; fi
      set_aside_trial "$dir" "$OUT/interrupted"
      if [[ -n "${CHECKPOINT:-}" ]]; then
        server=(--checkpoint "$CHECKPOINT")
      else
        server=(--policy "${POLICY:-oracle}" --episode "$ep")
      fi
      panovln serve-robot --server -c tables/realworld/sim-rehearsal "${server[@]}" --port "$port" &
      pid=$!
      trap 'kill "$pid" 2>/dev/null || true' EXIT
      wait_for_port "$port" "$pid"
      panovln serve-robot --sim -c tables/realworld/sim-rehearsal --episode "$ep" \
        --server-url "http://127.0.0.1:$port" --setting Simulated --out "$dir" "$@"
      kill "$pid" 2>/dev/null || true
      wait "$pid" 2>/dev/null || true
      trap - EXIT
    done
    table
    ;;
  *)
    sed -n '2,22p' "$0" >&2
    exit 2
    ;;
esac

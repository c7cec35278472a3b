#!/usr/bin/env bash
# Shared by the recipes that start a policy server and run robot trials (sourced, not run):
# commands/table_realworld.sh and commands/cpu_paper.sh.
set -euo pipefail
if [[ "${BASH_SOURCE[0]}" == "$0" ]]; then
  echo "commands/_server.sh is sourced by commands/table_realworld.sh and commands/cpu_paper.sh; run one of them" >&2
  exit 2
fi

wait_for_port() {  # wait until something listens on 127.0.0.1:$1 (pid $2 must stay alive)
  for _ in $(seq 1 600); do
    if (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; then return 0; fi
    kill -0 "$2" 2>/dev/null || { echo "the policy server exited" >&2; return 1; }
    sleep 0.5
  done
  echo "the policy server did not start listening on port $1" >&2
  return 1
}

trial_done() {  # trial_done DIR: the trial's log (DIR/TRIAL.jsonl) ends with its end event
  [[ -f $1/TRIAL.jsonl ]] && tail -n 1 "$1/TRIAL.jsonl" | grep -q '"event": *"end"'
}

set_aside_trial() {  # set_aside_trial DIR AREA: an interrupted trial's directory (no end event) moves to
  # AREA/NAME.TIME, so its partial log is kept but never counted, and the trial can run again
  [[ -d $1 ]] || return 0
  mkdir -p "$2"
  local to
  to="$2/$(basename "$1").$(date +%Y%m%d-%H%M%S)"
  mv "$1" "$to"
  echo "[trials] $1 was interrupted (no end event): moved to $to; running it again"
}

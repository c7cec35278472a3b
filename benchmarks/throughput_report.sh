#!/usr/bin/env bash
# The throughput figures of issue 15 in one go, on an otherwise idle machine (stop other work first):
#   1. batched evaluation: episodes/s and steps/s at eval.batch 1, 2, 4, 8, 16 with 1 and 2 worker processes
#      against the single-episode runner (batch 1, one worker) (RGB tiny policy that never stops, CGE,
#      16 val_unseen episodes) beside the rows without a model (forward, oracle-looking);
#   2. the tiny call against its bare forward + decode arithmetic;
#   3. the server: 16 concurrent clients, batched (robot.max_batch 8) vs unbatched, alternated;
#   4. the main job (`panovln eval`, no flags: 60 val_unseen episodes) with 1 and 2 torch threads per call.
# Output: OUT (default runs/throughput) holds one text file per figure.
set -euo pipefail
OUT=${OUT:-runs/throughput}
EPISODES=${EPISODES:-16}
mkdir -p "$OUT"
uptime | tee "$OUT/load.txt"
python benchmarks/bench_eval.py --policy-batch 2,4,8,16 --workers 1,2 --episodes "$EPISODES" | tee "$OUT/eval_batch.txt"
python benchmarks/bench_policy.py --overhead | tee "$OUT/policy_overhead.txt"
python benchmarks/bench_server.py --mode concurrent --repeats 2 | tee "$OUT/server.txt"
for t in 1 2; do
  rm -rf "$OUT/main-job-threads$t"
  /usr/bin/time -f "%e s wall, %U s user, %S s sys" panovln eval --set policy.cpu_threads=$t \
    --out "$OUT/main-job-threads$t" 2>&1 | tail -4 | tee "$OUT/main_job_threads$t.txt"
done
uptime | tee -a "$OUT/load.txt"

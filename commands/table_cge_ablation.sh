#!/usr/bin/env bash
# Paper Table "Execution strategy comparison" (fixed 1/6/12/18, random 1-18, CGE) on R2R-CE and
# RxR-CE val_unseen in habitat-sim, with one geometry-free H=18 checkpoint.
#
#   CHECKPOINT=path/to/checkpoint commands/table_cge_ablation.sh [extra panovln eval flags]
#
# Every row is the preset tables/cge-ablation/base plus flags: --bench r2r|rxr and the strategy,
# --fixed K (rows "Fixed: K actions"), --random --set cge.random_max=18 (row "Random: 1-18 actions",
# seeded per episode and call) or --cge (row "CGE (Ours)", B = 1.2, E_min = 4).
# Needs habitat-sim (conda install habitat-sim -c conda-forge -c aihabitat), the VLN-CE episodes
# under data/datasets and the MP3D scenes under data/scene_datasets (DESIGN §4.1). Every run
# resumes when re-run. Under torchrun / srun launch this script once per rank (each rank takes its
# share of the episodes; the last rank to finish writes summary.json), or pass --workers N.
set -euo pipefail
OUT=${OUT:-runs/cge-ablation}
ck=()
if [[ -n "${CHECKPOINT:-}" ]]; then ck=(--checkpoint "$CHECKPOINT"); fi
strategy_flags() {  # the execution-strategy flags of one table row
  case $1 in
    fixed-*) echo "--fixed ${1#fixed-}" ;;
    random) echo "--random --set cge.random_max=18" ;;
    cge) echo "--cge" ;;
  esac
}
runs=()
for strategy in fixed-1 fixed-6 fixed-12 fixed-18 random cge; do
  read -r -a flags <<< "$(strategy_flags "$strategy")"
  for bench in r2r rxr; do
    panovln eval -c tables/cge-ablation/base --bench "$bench" "${flags[@]}" "${ck[@]}" \
      --out "$OUT/${bench}-${strategy}" "$@"
    runs+=("$OUT/${bench}-${strategy}")
  done
done
# one row per strategy, R2R-CE (NE OS SR SPL) | RxR-CE (NE SR SPL nDTW), like the paper
panovln metrics "${runs[@]}" --format md --out "$OUT"
panovln metrics "${runs[@]}" --format latex --out "$OUT"
panovln metrics "${runs[@]}" --format json --out "$OUT" > /dev/null
panovln metrics "${runs[@]}"

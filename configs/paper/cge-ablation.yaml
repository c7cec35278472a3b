# Table "Execution strategy comparison" of the paper (\label{tab:cge_ablation}). `values` follow
# `columns` in order. One geometry-free H=18 checkpoint (one epoch, the paper's sampling), executed
# with each strategy. A run of ours whose strategy label equals a row label (`panovln metrics`
# labels fixed-k runs "Fixed: k actions") lands under that row in `--compare cge-ablation`.
id: cge-ablation
source: tab:cge_ablation
kind: table
title: Execution strategy comparison
caption: >-
  We compare fixed, random, and confidence-guided execution. CGE achieves the best navigation
  performance on both benchmarks.
label_header: Execution strategy
statements:
  - "Table~\\ref{tab:cge_ablation} compares fixed, random, and confidence-guided execution using the same geometry-free $H=18$ checkpoint, trained for one epoch with our sampling."
columns:
  - {key: r2r_NE, label: NE, group: R2R-CE, bench: r2r, metric: NE, unit: m, better: lower}
  - {key: r2r_OS, label: OS, group: R2R-CE, bench: r2r, metric: OS, unit: "%", better: higher}
  - {key: r2r_SR, label: SR, group: R2R-CE, bench: r2r, metric: SR, unit: "%", better: higher}
  - {key: r2r_SPL, label: SPL, group: R2R-CE, bench: r2r, metric: SPL, unit: "%", better: higher}
  - {key: rxr_NE, label: NE, group: RxR-CE, bench: rxr, metric: NE, unit: m, better: lower}
  - {key: rxr_SR, label: SR, group: RxR-CE, bench: rxr, metric: SR, unit: "%", better: higher}
  - {key: rxr_SPL, label: SPL, group: RxR-CE, bench: rxr, metric: SPL, unit: "%", better: higher}
  - {key: rxr_nDTW, label: nDTW, group: RxR-CE, bench: rxr, metric: nDTW, unit: "%", better: higher}
rows:
  #                                                    R2R: NE  OS    SR    SPL   RxR: NE  SR    SPL   nDTW
  - {id: fixed-1, label: "Fixed: 1 action", values: [4.42, 68.2, 64.6, 60.5, 4.11, 65.7, 55.6, 70.3]}
  - {id: fixed-6, label: "Fixed: 6 actions", values: [4.43, 70.8, 64.2, 58.7, 4.25, 65.4, 54.2, 69.0]}
  - {id: fixed-12, label: "Fixed: 12 actions", values: [4.65, 69.7, 61.4, 55.4, 4.98, 61.1, 46.4, 64.6]}
  - {id: fixed-18, label: "Fixed: 18 actions", values: [4.89, 67.0, 57.2, 50.9, 5.64, 54.9, 43.4, 59.8]}
  - {id: random, label: "Random: 1–18 actions", values: [4.62, 68.5, 61.3, 55.6, 5.07, 59.9, 52.3, 64.9]}
  - {id: cge, label: "CGE (Ours)", ours: true, note: "B = 1.2, E_min = 4 (tab:training_configuration)",
     values: [4.10, 71.0, 66.6, 61.5, 4.06, 66.5, 56.4, 70.8]}

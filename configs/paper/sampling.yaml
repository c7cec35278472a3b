# Table "Training data comparison" of the paper (\label{tab:sampling_ablation}): training-state
# sampling. `values` follow `columns` in order. The paper does not name the benchmark of this table
# (NE OS SR SPL are the columns it reports for R2R-CE elsewhere), so the columns carry no `bench`.
id: sampling
source: tab:sampling_ablation
kind: table
title: Training data comparison (training-state sampling)
caption: Training data comparison.
label_header: Sampling
statements:
  - "Both variants use a geometry-free $H=18$ architecture, 4,000 updates, and six-action execution."
  - "The random variant is the $H=18$ ERP run in Figure~\\ref{fig:action_horizon}."
  - "Comparable OS and higher SR indicate more reliable termination in the goal region, highlighting the value of learning when to change or end an action sequence."
columns:
  - {key: NE, label: NE, metric: NE, unit: m, better: lower}
  - {key: OS, label: OS, metric: OS, unit: "%", better: higher}
  - {key: SR, label: SR, metric: SR, unit: "%", better: higher}
  - {key: SPL, label: SPL, metric: SPL, unit: "%", better: higher}
rows:
  #                                            NE    OS    SR    SPL
  - {id: random, label: Random, values: [5.37, 70.7, 56.4, 49.5]}
  - {id: decision, label: Ours, ours: true, note: "turn- and termination-aware sampling (decision-centric)",
     values: [4.40, 69.9, 62.8, 57.2]}

# Figure "Prediction horizon ablation" of the paper (\label{fig:action_horizon}). The figure is a
# plot: the paper prints none of its values, nor which metric it plots, nor every horizon on its
# axis. What the text states is below. The one row is the point the text identifies with a table:
# "The random variant is the H=18 ERP run" — its values are those of tab:sampling_ablation, row
# Random (same_as); no other point of the curves is known.
id: horizon
source: fig:action_horizon
kind: figure
numbers_printed: false
title: Prediction horizon ablation
caption: >-
  Panoramic policies benefit from longer supervision and outperform perspective policies at longer
  horizons.
label_header: Policy
statements:
  - "We vary the prediction horizon while fixing the VLM, visual-token budget, and random-start sampling, training geometry-free policies for 4,000 updates (Figure~\\ref{fig:action_horizon})."
  - "ERP policies trail perspective policies at short horizons but overtake them as targets lengthen."
  - "Perspective performance peaks at $H=4$, while ERP favors $H=18$."
  - "ERP improves from $H=8$ to $H=18$ with execution fixed at six actions, linking the gain to longer supervision."
  - "The random variant is the $H=18$ ERP run in Figure~\\ref{fig:action_horizon}."
stated:
  - {what: best horizon of the perspective policies, value: 4, unit: actions, quote: "Perspective performance peaks at $H=4$"}
  - {what: best horizon of the ERP policies, value: 18, unit: actions, quote: "while ERP favors $H=18$"}
  - {what: updates per policy, value: 4000, unit: count, quote: "training geometry-free policies for 4,000 updates"}
columns:
  - {key: view, label: Observation, unit: text}
  - {key: H, label: H, unit: actions}
  - {key: NE, label: NE, metric: NE, unit: m, better: lower}
  - {key: OS, label: OS, metric: OS, unit: "%", better: higher}
  - {key: SR, label: SR, metric: SR, unit: "%", better: higher}
  - {key: SPL, label: SPL, metric: SPL, unit: "%", better: higher}
rows:
  - {id: erp-h18, label: "ERP, H=18", same_as: sampling/random,
     note: "from tab:sampling_ablation, row Random (the text: 'The random variant is the H=18 ERP run'); execution fixed at six actions",
     values: [ERP, 18, 5.37, 70.7, 56.4, 49.5]}

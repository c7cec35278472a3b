# Figure "Action uncertainty" of the paper (\label{fig:cge_uncertainty}): the action uncertainty
# u_{t,i} = -log q_{t,i}(a_hat) of Eq. (action_uncertainty). The figure is a plot and the paper
# prints none of its values, nor its axes: there are no rows. What the text states is below.
id: action-uncertainty
source: fig:cge_uncertainty
kind: figure
numbers_printed: false
title: Action uncertainty
caption: >-
  Uncertainty rises after an initial dip and varies across policy calls, motivating adaptive execution.
statements:
  - "Mean uncertainty rises after an initial dip, with substantial variation across policy calls (Figure~\\ref{fig:cge_uncertainty})."
notes:
  - "Settings of the paper's CGE (tab:training_configuration, not values of this figure): H = 18, B = 1.2, E_min = 4."
columns: []
rows: []

# Figure "Training data comparison" of the paper (\label{fig:data_scale_ablation}): data sources at
# matched trajectory counts on R2R-CE Val-Unseen. The figure is a plot and the paper prints none of
# its values, nor its training scales or plotted metric: there are no rows. What the text states is
# below.
id: data-scale
source: fig:data_scale_ablation
kind: figure
numbers_printed: false
title: Training data comparison (data scale)
caption: >-
  We compare data sources across training scales on R2R-CE Val-Unseen. Our data consistently delivers
  the best navigation performance.
statements:
  - "We compare ScaleVLN~\\citep{scalevln}, ScaleVLN-rewrite, and our data at matched trajectory counts, using PanoVGGT and CGE without DAgger~\\citep{dagger} (Figure~\\ref{fig:data_scale_ablation})."
  - "ScaleVLN-rewrite retains the original routes and regenerates instructions using our instruction pipeline."
  - "Its gains over ScaleVLN demonstrate the benefit of improved instruction quality."
  - "Our full pipeline yields further gains across training scales by combining clear instructions with decision-rich routes, providing repeated supervision for language-guided selection among paths visible in a panorama."
notes:
  - "Series: ScaleVLN, ScaleVLN-rewrite, ours (presets tables/data-scale/*); x: trajectory count (values not stated); y: not stated."
columns: []
rows: []

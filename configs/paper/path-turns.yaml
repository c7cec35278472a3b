# Figure "Reference-path turn distribution" of the paper (\label{fig:reference_path_turns}):
# 15° categories of turns along R2R-CE and RxR-CE reference paths. The figure is a histogram and the
# paper prints none of its bars: there are no rows. The text states two numbers (below).
id: path-turns
source: fig:reference_path_turns
kind: figure
numbers_printed: false
title: Reference-path turn distribution
caption: >-
  Reference-path turn distribution in R2R-CE and RxR-CE, normalized over 54,457 turns of at least 30°.
  The 45°–180° categories account for 53.3% of turns.
statements:
  - "The pooled distribution uses $15^\\circ$ angle categories and is normalized over 54,457 turns of at least $30^\\circ$."
  - "The $45^\\circ$--$180^\\circ$ categories account for 53.3\\% of these turns, showing that substantial direction changes are common in the reference routes."
stated:
  - {what: turns of at least 30° in the reference paths, value: 54457, unit: count, quote: "normalized over 54,457 turns of at least $30^\\circ$"}
  - {what: share of turns in the 45°–180° categories, value: 53.3, unit: "%", quote: "categories account for 53.3\\% of these turns"}
  - {what: category width, value: 15, unit: deg, quote: "uses $15^\\circ$ angle categories"}
columns: []
rows: []

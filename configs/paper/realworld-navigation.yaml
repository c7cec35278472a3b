# Figure "Real-world navigation performance" of the paper (\label{fig:realworld_navigation}): SR and
# NE per setting for five methods on a Unitree Go2. The figure is a plot and the paper prints none of
# its values: there are no rows. The columns say what the figure plots (per the caption); what the
# text states is below. Our trials' per-setting SR/NE: `panovln metrics --realworld TRIAL.jsonl…`.
id: realworld-navigation
source: fig:realworld_navigation
kind: figure
numbers_printed: false
title: Real-world navigation performance
caption: >-
  We compare SR and NE on 20 shared instruction–route pairs each in Hallway, Office, and Campus and
  achieves the best navigation performance.
label_header: Method
statements:
  - "We compare NaVid~\\citep{navid}, NaVILA~\\citep{navila}, StreamVLN~\\citep{streamvln}, JanusVLN~\\citep{janusvln}, and PanoVLN on 20 shared instruction--route pairs per setting, without scene-specific fine-tuning."
  - "Hallway tests successive turns; Office adds clutter and room transitions."
  - "NaVid struggles with instruction progress over long routes, while clutter and room transitions disrupt NaVILA in Office."
  - "StreamVLN and JanusVLN handle indoor routes more reliably but struggle to transfer to open outdoor layouts in Campus."
stated:
  - {what: instruction–route pairs per setting, value: 20, unit: count, quote: "on 20 shared instruction--route pairs per setting"}
notes:
  - "Series: NaVid, NaVILA, StreamVLN, JanusVLN, PanoVLN."
columns:
  - {key: hallway_SR, label: SR, group: Hallway, metric: SR, unit: "%", better: higher}
  - {key: hallway_NE, label: NE, group: Hallway, metric: NE, unit: m, better: lower}
  - {key: office_SR, label: SR, group: Office, metric: SR, unit: "%", better: higher}
  - {key: office_NE, label: NE, group: Office, metric: NE, unit: m, better: lower}
  - {key: campus_SR, label: SR, group: Campus, metric: SR, unit: "%", better: higher}
  - {key: campus_NE, label: NE, group: Campus, metric: NE, unit: m, better: lower}
rows: []

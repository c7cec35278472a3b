# Table "Real-world execution efficiency" of the paper (\label{tab:realworld_efficiency}): means
# of the per-trial values (Appendix "Real-world execution metrics", DESIGN §4.4). Compare robot
# trials with `panovln metrics --realworld TRIAL.jsonl… --compare realworld-efficiency`.
id: realworld-efficiency
source: tab:realworld_efficiency
kind: table
title: Real-world execution efficiency
caption: PanoVLN achieves the best overall navigation efficiency among the compared methods.
label_header: Method
statements:
  - "All methods use a Unitree Go2, the same Insta360 X5 mounted $1.5\\,\\mathrm{m}$ above ground, and a remote RTX 3090."
  - "PanoVLN uses approximately $12\\,\\mathrm{GB}$ of GPU memory; network overhead averages $272\\,\\mathrm{ms}$ per call, excluding inference."
  - "Execution is synchronous: the robot waits for a response, executes its actions, then requests the next prediction."
  - "For each method, the table reports the arithmetic mean of each trial-level metric over the evaluated trials."
stated:
  - {what: PanoVLN GPU memory, value: 12, unit: GB, quote: "PanoVLN uses approximately $12\\,\\mathrm{GB}$ of GPU memory"}
  - {what: mean network overhead per call, value: 272, unit: ms, quote: "network overhead averages $272\\,\\mathrm{ms}$ per call, excluding inference"}
  - {what: camera height above ground, value: 1.5, unit: m, quote: "mounted $1.5\\,\\mathrm{m}$ above ground"}
columns:
  - {key: Time, label: Time, group: Navigation, metric: Time, unit: s, better: lower}
  - {key: Speed, label: Speed, group: Navigation, metric: Speed, unit: cm/s, better: higher}
  - {key: Wait, label: Wait, group: Continuity, metric: Wait, unit: "%", better: lower}
  - {key: Pauses, label: Pauses, group: Continuity, metric: Pauses, unit: count, better: lower}
  - {key: Calls, label: Calls, group: Planning, metric: Calls, unit: count, better: lower}
  - {key: Latency, label: Latency, group: Planning, metric: Latency, unit: s, better: lower}
rows:
  #                                               Time   Speed Wait  Pauses Calls  Latency
  - {id: navid, label: NaVid, values: [135.2, 12.9, 23.2, 15.7, 29.4, 0.90]}
  - {id: navila, label: NaVILA, values: [194.0, 8.2, 24.7, 29.6, 41.3, 1.05]}
  - {id: streamvln, label: StreamVLN, values: [117.8, 13.3, 27.1, 8.3, 34.3, 0.58]}
  - {id: janusvln, label: JanusVLN, values: [412.9, 5.3, 39.2, 95.3, 101.7, 1.32]}
  - {id: panovln, label: "PanoVLN (Ours)", ours: true, values: [86.4, 25.7, 13.6, 5.4, 7.4, 1.08]}

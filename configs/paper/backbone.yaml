# Table "VLM backbone comparison" of the paper (\label{tab:backbone_ablation}); ids as the presets
# tables/backbone/*. `values` follow `columns` in order.
id: backbone
source: tab:backbone_ablation
kind: table
title: VLM backbone comparison
caption: >-
  VLM backbone comparison on R2R-CE and RxR-CE Val-Unseen. All backbones use the full training-data
  configuration, PanoVGGT, CGE, and H=18.
label_header: Backbone
statements:
  - "Qwen3-VL-4B already achieves 76.2\\% and 75.7\\% SR on R2R-CE and RxR-CE, respectively, with corresponding SPL scores of 70.4\\% and 64.9\\%."
  - "Replacing it with Qwen3.5-4B improves SR by 1.1 and 2.3 points, respectively, and also improves the remaining reported metrics."
stated:
  - {what: "Qwen3.5-4B over Qwen3-VL-4B: SR gain, R2R-CE", value: 1.1, unit: "%", quote: "improves SR by 1.1 and 2.3 points"}
  - {what: "Qwen3.5-4B over Qwen3-VL-4B: SR gain, RxR-CE", value: 2.3, unit: "%", quote: "improves SR by 1.1 and 2.3 points"}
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
  #                                                      R2R: NE  OS    SR    SPL   RxR: NE  SR    SPL   nDTW
  - {id: qwen2.5-vl-7b, label: Qwen2.5-VL-7B, values: [2.96, 82.2, 75.9, 68.6, 2.88, 76.3, 65.1, 72.7]}
  - {id: qwen3-vl-4b, label: Qwen3-VL-4B, values: [2.91, 81.5, 76.2, 70.4, 2.96, 75.7, 64.9, 71.6]}
  - {id: qwen3.5-4b, label: Qwen3.5-4B, ours: true, same_as: main/panovln,
     note: "the default backbone (shaded in the paper)",
     values: [2.83, 83.1, 77.3, 70.6, 2.85, 78.0, 65.9, 73.3]}

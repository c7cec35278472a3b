# Table "Geometry encoder comparison" of the paper (\label{tab:spatial_encoder_ablation}).
# `values` follow `columns` in order. Frozen encoders, the same fusion, visual-token budget and CGE.
id: geometry-encoder
source: tab:spatial_encoder_ablation
kind: table
title: Geometry encoder comparison
caption: >-
  We compare geometric features from different encoders. PanoVGGT yields the highest success rates on
  both benchmarks.
label_header: Extra encoder
statements:
  - "We compare frozen UniK3D~\\citep{unik3d}, DA$^2$~\\citep{da2}, DAP~\\citep{dap}, and PanoVGGT encoders with the same fusion design, visual-token budget, and CGE (Table~\\ref{tab:spatial_encoder_ablation})."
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
  #                                           R2R: NE  OS    SR    SPL   RxR: NE  SR    SPL   nDTW
  - {id: none, label: "None", same_as: cge-ablation/cge, values: [4.10, 71.0, 66.6, 61.5, 4.06, 66.5, 56.4, 70.8]}
  - {id: unik3d, label: UniK3D, values: [3.77, 73.2, 67.8, 63.3, 3.92, 65.4, 57.3, 68.1]}
  - {id: da2, label: "DA²", values: [4.01, 72.3, 65.5, 61.6, 4.35, 63.0, 55.9, 67.7]}
  - {id: dap, label: DAP, values: [4.15, 70.9, 64.5, 60.4, 4.48, 61.1, 54.3, 66.5]}
  - {id: panovggt, label: "PanoVGGT (Ours)", ours: true, same_as: data-composition/vlnce,
     values: [3.91, 73.6, 68.6, 63.7, 4.02, 67.1, 57.2, 71.5]}

# Table "Training data composition" of the paper (\label{tab:data_ablation}). The paper's rows have
# no label column, only the four Training-data check marks; the labels and ids here name those check
# marks (ids as the presets tables/data-composition/*). `values` follow `columns` in order.
id: data-composition
source: tab:data_ablation
kind: table
title: Training data composition
caption: >-
  Training data composition on R2R-CE and RxR-CE Val-Unseen. All settings retain PanoVGGT, CGE, and the
  H=18 prediction setting.
label_header: Training data
statements:
  - "Starting from R2R-CE and RxR-CE, DAgger raises SR by 5.3 and 7.0 points and SPL by 4.2 and 6.7 points, respectively."
  - "This configuration corresponds to PanoVLN$^\\dagger$ in Table~\\ref{tab:simulation_main}."
  - "Adding our constructed dataset further improves SR by 3.4/3.9 points and SPL by 2.7/2.0 points, yielding the full PanoVLN model."
  - "RxR-CE nDTW also increases from 71.4 to 73.3, indicating closer agreement with the instructed route alongside better completion."
stated:
  - {what: "DAgger: SR gain, R2R-CE", value: 5.3, unit: "%", quote: "DAgger raises SR by 5.3 and 7.0 points"}
  - {what: "DAgger: SR gain, RxR-CE", value: 7.0, unit: "%", quote: "DAgger raises SR by 5.3 and 7.0 points"}
  - {what: "DAgger: SPL gain, R2R-CE", value: 4.2, unit: "%", quote: "SPL by 4.2 and 6.7 points"}
  - {what: "DAgger: SPL gain, RxR-CE", value: 6.7, unit: "%", quote: "SPL by 4.2 and 6.7 points"}
  - {what: "PanoVLN data: SR gain, R2R-CE", value: 3.4, unit: "%", quote: "further improves SR by 3.4/3.9 points"}
  - {what: "PanoVLN data: SR gain, RxR-CE", value: 3.9, unit: "%", quote: "further improves SR by 3.4/3.9 points"}
  - {what: "PanoVLN data: SPL gain, R2R-CE", value: 2.7, unit: "%", quote: "SPL by 2.7/2.0 points"}
  - {what: "PanoVLN data: SPL gain, RxR-CE", value: 2.0, unit: "%", quote: "SPL by 2.7/2.0 points"}
columns:
  - {key: r2r_data, label: R2R, group: Training data, unit: flag}
  - {key: rxr_data, label: RxR, group: Training data, unit: flag}
  - {key: dagger, label: DAgger, group: Training data, unit: flag}
  - {key: panovln_data, label: PanoVLN, group: Training data, unit: flag}
  - {key: r2r_NE, label: NE, group: R2R-CE, bench: r2r, metric: NE, unit: m, better: lower}
  - {key: r2r_OS, label: OS, group: R2R-CE, bench: r2r, metric: OS, unit: "%", better: higher}
  - {key: r2r_SR, label: SR, group: R2R-CE, bench: r2r, metric: SR, unit: "%", better: higher}
  - {key: r2r_SPL, label: SPL, group: R2R-CE, bench: r2r, metric: SPL, unit: "%", better: higher}
  - {key: rxr_NE, label: NE, group: RxR-CE, bench: rxr, metric: NE, unit: m, better: lower}
  - {key: rxr_SR, label: SR, group: RxR-CE, bench: rxr, metric: SR, unit: "%", better: higher}
  - {key: rxr_SPL, label: SPL, group: RxR-CE, bench: rxr, metric: SPL, unit: "%", better: higher}
  - {key: rxr_nDTW, label: nDTW, group: RxR-CE, bench: rxr, metric: nDTW, unit: "%", better: higher}
rows:
  #      R2R   RxR   DAgger PanoVLN   R2R: NE  OS    SR    SPL   RxR: NE  SR    SPL   nDTW
  - {id: vlnce, label: "R2R + RxR", same_as: geometry-encoder/panovggt,
     values: [true, true, false, false, 3.91, 73.6, 68.6, 63.7, 4.02, 67.1, 57.2, 71.5]}
  - {id: vlnce-dagger, label: "R2R + RxR + DAgger", same_as: main/panovln-dagger-only,
     values: [true, true, true, false, 3.10, 79.7, 73.9, 67.9, 3.14, 74.1, 63.9, 71.4]}
  - {id: vlnce-dagger-panovln, label: "R2R + RxR + DAgger + PanoVLN", ours: true, same_as: main/panovln,
     values: [true, true, true, true, 2.83, 83.1, 77.3, 70.6, 2.85, 78.0, 65.9, 73.3]}

# Table "Simulation benchmark comparison" of the paper (\label{tab:simulation_main}), transcribed
# cell by cell. `values` follow `columns` in order; null is the paper's "--" (not reported);
# flags are the Observation check marks. `block` numbers the \midrule-separated groups of rows.
id: main
source: tab:simulation_main
kind: table
title: Simulation benchmark comparison
caption: >-
  We evaluate performance on R2R-CE and RxR-CE Val-Unseen with the indicated observation modalities.
  * denotes the waypoint predictor from BridgeVLN; † denotes training without navigation data beyond
  R2R-CE and RxR-CE. NE is in meters; other scores are percentages. PanoVLN achieves the highest SR and
  SPL on both benchmarks.
label_header: Method
notes:
  - "* (the paper's $^*$): the waypoint predictor from BridgeVLN; † ($^\\dagger$): trained without navigation
    data beyond R2R-CE and RxR-CE. Row ids of † rows end in -restricted, except PanoVLN†: panovln-dagger-only, as its preset tables/main/panovln-dagger-only."
  - "Bold marks in the paper (best values) are not transcribed; ours: true marks the shaded PanoVLN rows."
stated:
  - what: PanoVLN SR margin over the previous best, R2R-CE
    value: 11.9
    unit: "%"
    quote: "PanoVLN achieves state-of-the-art SR of 77.3\\% on R2R-CE and 78.0\\% on RxR-CE, exceeding the previous best results by 11.9 and 8.7 percentage points, respectively"
  - what: PanoVLN SR margin over the previous best, RxR-CE
    value: 8.7
    unit: "%"
    quote: "exceeding the previous best results by 11.9 and 8.7 percentage points, respectively"
columns:
  - {key: pano, label: Pano., group: Observation, unit: flag}
  - {key: odo, label: Odo., group: Observation, unit: flag}
  - {key: depth, label: Depth, group: Observation, unit: flag}
  - {key: srgb, label: S.RGB, group: Observation, unit: flag}
  - {key: r2r_NE, label: NE, group: R2R Val-Unseen, bench: r2r, metric: NE, unit: m, better: lower}
  - {key: r2r_OS, label: OS, group: R2R Val-Unseen, bench: r2r, metric: OS, unit: "%", better: higher}
  - {key: r2r_SR, label: SR, group: R2R Val-Unseen, bench: r2r, metric: SR, unit: "%", better: higher}
  - {key: r2r_SPL, label: SPL, group: R2R Val-Unseen, bench: r2r, metric: SPL, unit: "%", better: higher}
  - {key: rxr_NE, label: NE, group: RxR Val-Unseen, bench: rxr, metric: NE, unit: m, better: lower}
  - {key: rxr_SR, label: SR, group: RxR Val-Unseen, bench: rxr, metric: SR, unit: "%", better: higher}
  - {key: rxr_SPL, label: SPL, group: RxR Val-Unseen, bench: rxr, metric: SPL, unit: "%", better: higher}
  - {key: rxr_nDTW, label: nDTW, group: RxR Val-Unseen, bench: rxr, metric: nDTW, unit: "%", better: higher}
rows:
  #        Pano.  Odo.   Depth  S.RGB   R2R: NE  OS    SR    SPL     RxR: NE  SR    SPL   nDTW
  - {id: cma-waypoint, label: "CMA*", cite: bridgevln, block: 1,
     values: [true, true, true, false, 6.20, 52.0, 41.0, 36.0, 8.76, 26.5, 22.1, 47.0]}
  - {id: gridmm, label: "GridMM*", cite: gridmm, block: 1,
     values: [true, true, true, false, 5.11, 61.0, 49.0, 41.0, null, null, null, null]}
  - {id: etpnav, label: "ETPNav*", cite: etpnav, block: 1,
     values: [true, true, true, false, 4.71, 65.0, 57.0, 49.0, 5.64, 54.7, 44.8, 61.9]}
  - {id: hnr, label: "HNR*", cite: hnr, block: 1,
     values: [true, true, true, false, 4.42, 67.0, 61.0, 51.0, 5.50, 56.3, 46.7, 63.5]}
  - {id: scalevln, label: "ScaleVLN*", cite: scalevln, block: 1,
     values: [true, true, true, false, 4.80, null, 55.0, 51.0, null, null, null, null]}
  - {id: instructnav, label: InstructNav, cite: instructnav, block: 2,
     values: [true, true, true, false, 6.89, null, 31.0, 24.0, null, null, null, null]}
  - {id: law, label: LAW, cite: law, block: 2,
     values: [false, true, true, true, 6.83, 44.0, 35.0, 31.0, 10.90, 8.0, 8.0, 38.0]}
  - {id: cm2, label: "CM²", cite: cm2, block: 2,
     values: [false, true, true, true, 7.02, 41.5, 34.3, 27.6, null, null, null, null]}
  - {id: ws-mgmap, label: WS-MGMap, cite: wsmgmap, block: 2,
     values: [false, true, true, true, 6.28, 47.6, 38.9, 34.3, null, null, null, null]}
  - {id: cma, label: CMA, cite: r2rce, block: 2,
     values: [false, false, true, true, 7.37, 40.0, 32.0, 30.0, null, null, null, null]}
  - {id: mapnav-restricted, label: "MapNav†", cite: mapnav, block: 3,
     values: [false, true, true, true, 4.93, 53.0, 39.7, 37.2, 7.62, 32.6, 27.7, 43.5]}
  - {id: streamvln-restricted, label: "StreamVLN†", cite: streamvln, block: 3,
     values: [false, false, false, true, 5.43, 62.5, 52.8, 47.2, 6.72, 48.6, 42.5, 60.2]}
  - {id: aux-think-restricted, label: "Aux-Think†", cite: auxthink, block: 3,
     values: [false, false, false, true, 6.08, 60.0, 54.8, 46.9, 6.24, 52.2, 40.2, null]}
  - {id: janusvln-restricted, label: "JanusVLN†", cite: janusvln, block: 3,
     values: [false, false, false, true, 5.17, 58.0, 52.8, 49.2, 6.46, 51.4, 44.3, 59.1]}
  - {id: correctnav-restricted, label: "CorrectNav†", cite: correctnav, block: 3,
     values: [false, false, false, true, 4.24, 67.5, 65.1, 62.3, 4.09, 69.3, 63.3, 75.2]}
  - {id: panovln-dagger-only, label: "PanoVLN† (Ours)", block: 3, ours: true, same_as: data-composition/vlnce-dagger,
     values: [true, false, false, false, 3.10, 79.7, 73.9, 67.9, 3.14, 74.1, 63.9, 71.4]}
  - {id: navid, label: NaVid, cite: navid, block: 4,
     values: [false, false, false, true, 5.47, 49.1, 37.4, 35.9, null, null, null, null]}
  - {id: uni-navid, label: Uni-NaVid, cite: uninavid, block: 4,
     values: [false, false, false, true, 5.58, 53.3, 47.0, 42.7, 6.24, 48.7, 40.9, null]}
  - {id: navila, label: NaVILA, cite: navila, block: 4,
     values: [false, false, false, true, 5.22, 62.5, 54.0, 49.0, 6.77, 49.3, 44.0, 58.8]}
  - {id: streamvln, label: StreamVLN, cite: streamvln, block: 4,
     values: [false, false, false, true, 4.90, 63.6, 56.4, 50.2, 5.65, 54.4, 45.4, 63.7]}
  - {id: janusvln, label: JanusVLN, cite: janusvln, block: 4,
     values: [false, false, false, true, 4.78, 65.2, 60.5, 56.8, 6.06, 56.2, 47.5, 62.1]}
  - {id: dualvln, label: DualVLN, cite: dualvln, block: 4,
     values: [false, false, false, true, 4.05, 70.7, 64.3, 58.5, 4.58, 61.4, 51.8, 70.0]}
  - {id: awarevln, label: AwareVLN, cite: awarevln, block: 4,
     values: [false, false, false, true, 4.02, 73.5, 65.4, 55.1, 3.95, 67.6, 56.1, 65.7]}
  - {id: panovln, label: "PanoVLN (Ours)", block: 4, ours: true, same_as: data-composition/vlnce-dagger-panovln,
     values: [true, false, false, false, 2.83, 83.1, 77.3, 70.6, 2.85, 78.0, 65.9, 73.3]}

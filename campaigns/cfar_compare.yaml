# CA, OS and GO CFAR on the same target-absent and target-present CPIs (paper Appendix Detector
# characterization, "Comparison of CFAR estimators"): every other stage fixed, the same seeds,
# so each estimator sees the same noise, clutter and echo. One sensing pass per CPI stores what
# every threshold needs: the raw-margin histogram of all gated cells (target absent) and the
# 512 cells of largest raw margin with their range/Doppler bins (target present). The ROC is
# swept over every histogram edge (a common threshold offset) in one vectorised pass.
extends: detector_pfa.yaml
campaign: cfar_compare
description: CA / OS / GO CFAR, target-absent flat scene and the +0 dBsm operating transit, 4 seeds.
seeds: [2001, 2002, 2003, 2004]
notes:
  transit: >-
    Target present: the flat-LOS transit at the appendix's +0 dBsm operating point (as in
    detector_pd, configuration rcs_0), 64 CPIs.
  thresholds: >-
    The comparison reads only the raw margins (before alpha), so it does not depend on the
    configured threshold; that only sets detections.parquet. OS keeps detector_pfa's calibrated
    threshold, so absent_os is exactly the calibration replay of seeds 2001-2004 (its sensing stage
    is shared from the cache with detector_pfa); CA and GO use their closed-form alpha at 1e-4.
  censoring: >-
    P_D at a threshold is decided from the on-target cells among the 512 exported ones; a CPI
    none of whose on-target cells is listed is undecidable at thresholds at or below its
    512th margin. The family reports such CPIs (censored_*); they are counted as misses.
metrics:
  families: [cfar_compare]
configurations:
  absent_ca:
    sensing: {cfar: {kind: ca, threshold_mode: closed_form}}
  absent_os: {}                   # = detector_pfa baseline (OS, calibrated)
  absent_go:
    sensing: {cfar: {kind: go, threshold_mode: closed_form}}
  present_ca:
    targets: &present
      - name: uav1
        trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}
        rcs: {kind: explicit, rcs_dbsm: 0.0}
    sensing: {cfar: {kind: ca, threshold_mode: closed_form}, export_margins: false, export_candidates: 512}
  present_os:
    targets: *present
    sensing: {cfar: {kind: os}, export_margins: false, export_candidates: 512}
  present_go:
    targets: *present
    sensing: {cfar: {kind: go, threshold_mode: closed_form}, export_margins: false, export_candidates: 512}

# Ideal-channel observability of the 2x4 UPA (paper Appendix "Elevation sensing with a planar
# array", Observability, and the climbing-target check): the offline harness of metric family
# upa_ideal (isac_cli/studies/upa.py, isac_cli/tracking/harness.py).
extends: upa.yaml
campaign: upa_offline
description: >-
  Clean per-CPI echo (no noise, clutter, CFO or CFAR) through the gNB transforms and the
  separable estimator; 3-D EKF from a deliberately wrong altitude; the transposed 4x2 array;
  a climbing target.
seeds: [1001]
notes:
  harness: >-
    Each run is the harness of family upa_ideal, computed by `isac aggregate` from the run's
    configuration over the whole trajectory (harness_scenario: num_cpi ignored). The executor's
    own live run is one CPI long (num_cpi: 1) and is not read: the executor cannot run a harness,
    so the campaign only carries the configurations, the cache and the record. The study is
    noiseless: one seed.
  start: >-
    tracker.init_height_m (40 m, 15 m below the truth, from upa.yaml) is where the harness starts
    every track, elevation notwithstanding (the deliberately wrong altitude); climb sets it null,
    so its track starts where the first detection's elevation puts it (production initiator).
  gate: >-
    upa.yaml's 200 m gate: the climb's excess range reaches 92 m (an 85 m gate would cut its
    last CPIs); a CPI whose true excess range lies outside the gate has no detection.
  climb: >-
    From (27, -40, 40) to (27, 42, 80) m at 2 m/s: true elevation at the gNB 15.3 -> 32.4 deg
    (the paper sweeps 15.7-33 deg), 71 CPIs.
num_cpi: 1
metrics:
  families: [upa_ideal]
configurations:
  upa: {}                 # 2x4: 4 columns along y (1.5 lambda), 2 rows along z (0.5 lambda)
  transposed:             # 4x2: the long baseline vertical, the short one horizontal
    gnb: {array: {kind: upa, num_rows: 4, num_cols: 2, spacing_wavelengths: 0.5}}
  climb:
    targets:
      - name: uav1
        trajectory: {kind: transit, start_m: [27.0, -40.0, 40.0], end_m: [27.0, 42.0, 80.0], speed_mps: 2.0}
        rcs: {kind: explicit, rcs_dbsm: 0.0}
    tracker: {init_height_m: null}

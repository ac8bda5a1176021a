# Flat-LOS transit (paper Sec. Simulation Setup, Tables params/simtarget).
campaign: flat_los
description: UAV transit at x = 27 m, z = 55 m, y -40 -> +42 m at 2 m/s over the flat dry-ground scene.
scene: ../scenes/flat_los.yaml
seeds: [1001, 1002, 1003, 1004, 1005]
notes:
  rcs: >-
    The paper's 3 m diffuse sphere (scattering coefficient 0.9) measures +13.9 dBsm mean bistatic
    RCS in Sionna RT; stated explicitly here rather than derived (the Lambertian-sphere model
    pi r^2 S^2 gives 13.6 dBsm).
  cpis: >-
    82 m at 2 m/s is 41 s, i.e. 64 CPIs of 640 ms; the paper's "about 79" is not reproduced by
    this geometry and is not padded to.
radio:
  carrier_hz: 3319.68e6
  scs_hz: 30.0e3
  num_prb: 106
  ue_tx_power_dbm: 23.0
  gnb_noise_figure_db: 5.0
  noise_bandwidth_hz: 38.16e6
srs: {num_tones: 624, comb: 2, period_s: 0.010, num_occasions: 64}
gnb:
  position_m: [-75.0, 0.0, 10.0]
  array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}
ues:
  - {name: ue1, position_m: [55.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}
targets:
  - name: uav1
    trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
channel: {tracer: analytic, fidelity: estimate, num_static_taps: 2}
impairments: {profile: ideal, cfo_hz: 1.5, cfo_random_phase: true}   # a CFO the gNB estimates and removes
sensing:
  # Paper Table params; choices the paper leaves open are marked.
  clutter_rank: 1
  num_range_bins: 4096
  num_doppler_bins: 128
  range_window: none
  doppler_window: hann          # choice: tapers the 64-occasion slow time (-31 dB sidelobes)
  cfar: {kind: os, percentile: 75, guard_cells: [14, 5], training_cells: [28, 8], pfa: 1.0e-4,
         threshold_mode: empirical, offset_db: 0.0}   # empirical operating point: alpha = 1
  range_gate_m: [0.0, 85.0]
  nms_range_radius_bins: 18
  nms_doppler_radius_bins: null # single peak per 18-bin range neighbourhood, all Doppler
  keep_within_db: 20.0          # keep-strongest: drop peaks > 20 dB below the CPI's strongest
  max_detections: 16
  rd_snapshot_cpis: [0]         # stored range-Doppler maps (before/after deflation) for the figure
tracker:
  # Paper Table params (EKF rows) and Sec. EKF xApp Integration: 1-of-1 initiation, coast
  # limit 5, identifiers from a fixed pool of three reusable slots.
  kind: 2d
  sigma_a_mps2: 0.5
  sigma_range_m: 8.0
  sigma_range_rate_mps: 0.89
  sigma_azimuth_deg: 9.0
  height_prior_m: 55.0
  gate: 16.0
  confirm_m: 1
  confirm_n: 1
  coast_limit: 5
  id_policy: pool
  id_pool_size: 3
  bridging: {enabled: false, period_s: 1.0, horizon_s: 8.0}
configurations:
  baseline: {}
  hlow:                 # ablation: height prior mismatched to a low-altitude class
    tracker: {height_prior_m: 15.0}
  sigold:               # ablation: monostatic c/(2B) range noise
    tracker: {sigma_range_m: 4.0}
  bridge:               # time-driven coast-bridging on the baseline detections
    tracker: {bridging: {enabled: true}}
  subbin:               # parabolic (log-power) sub-bin peak interpolation in range and Doppler
    sensing: {subbin: parabolic}
  calibrated:           # tracker on the calibrated OS-CFAR (paper App. Detector characterization): alpha_OS(1e-4)
    sensing:            # times the offset learned on the target-absent seeds 2001-2004 of detector_pfa.yaml
      cfar: {threshold_mode: calibrated, offset_db: -2.820, calibration_seeds: [2001, 2002, 2003, 2004]}
  # -- the same configurations under the testbed impairment profile (isac_cli/config/profiles/
  #    testbed.yaml: every parameter's source or calibration). `isac render-tex` renders these
  #    (--profile testbed, the default); `--profile ideal` renders the ones above.
  testbed:
    impairments: {profile: testbed}
  hlow_testbed:
    impairments: {profile: testbed}
    tracker: {height_prior_m: 15.0}
  sigold_testbed:
    impairments: {profile: testbed}
    tracker: {sigma_range_m: 4.0}
  bridge_testbed:
    impairments: {profile: testbed}
    tracker: {bridging: {enabled: true}}
  subbin_testbed:
    impairments: {profile: testbed}
    sensing: {subbin: parabolic}
  calibrated_testbed:   # the offset learned on the testbed's own target-absent replay (detector_pfa.yaml's twin)
    impairments: {profile: testbed}
    sensing:
      cfar: {threshold_mode: calibrated, offset_db: -2.870, calibration_seeds: [2001, 2002, 2003, 2004]}
  # -- one testbed mechanism at a time (the others set to zero): which mechanism moves which quantity
  testbed_bias:         # the constant timing-reference error only (-8 m)
    impairments: {profile: testbed, timing_cpi_sigma_s: 0.0, timing_jitter_sigma_s: 0.0}
  testbed_spread:       # the per-CPI timing-reference error only (2.3 m spread)
    impairments: {profile: testbed, timing_offset_s: 0.0, timing_jitter_sigma_s: 0.0}
  testbed_jitter:       # the falsified candidate's per-occasion timing jitter only (rank-1 clutter residual)
    impairments: {profile: cand_jitter, timing_offset_s: 0.0, timing_cpi_sigma_s: 0.0}

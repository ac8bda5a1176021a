# Mechanisms behind the live altitude rows of campaigns/upa.yaml and multistatic.yaml (paper
# Apps. "Elevation sensing with a planar array" and "Multistatic geometry"): one change per
# configuration against a cell of that stack, same seeds, so every difference is the change's.
extends: multistatic.yaml
campaign: altitude_mechanisms
description: >-
  The 85 m gate; the strongest detection only; an unobservable height started at the truth; the
  ULA's cone-angle bearing model; the testbed profile's three timing mechanisms one at a time.
seeds: [1001, 1002, 1003, 1004, 1005]
notes:
  strongest: >-
    *_strongest report only the strongest detection of each pair and CPI
    (sensing.max_detections: 1). The cells admit every peak within 20 dB of it (keep_within_db)
    at the empirical threshold alpha = 1: about 0.5-0.7 noise peaks per pair and CPI at 0 dBsm,
    which a 3-D track with a poorly observed height lets in.
  init55: >-
    ula_1ue_init55 is ula_1ue_strongest with the track started at the true 55 m instead of 40 m
    (tracker only, same detections): an unobservable height ends where it starts.
  cone: >-
    ula_2ue_cone is ula_2ue_strongest with the ULA's own bearing model asin(u_y)
    (tracker.azimuth_model: cone; tracker only).
  testbed: >-
    upa_1ue_testbed_<m> is upa_1ue under the testbed profile with only mechanism m on (the other
    two set to zero): offset (the -8 m timing-reference bias), spread (the 2.3 m per-CPI
    reference error), jitter (the per-occasion jitter: the rank-1 clutter residual).
  no_clutter: >-
    upa_1ue_no_clutter has no static paths (channel.num_static_taps: 0), no deflation
    (sensing.clutter_rank: 0) and no CFO (with no clutter the CFO estimate would lock onto the
    echo's own Doppler, so it is off as well): what the broadside CPIs lose to the zero-Doppler
    clutter removal.
configurations:
  gate85:               # upa_1ue with the canonical single-pair 85 m gate
    sensing: {range_gate_m: [0.0, 85.0]}
  ula_1ue_strongest:
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    sensing: {max_detections: 1}
  ula_1ue_init55:
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    sensing: {max_detections: 1}
    tracker: {init_height_m: 55.0}
  ula_2ue_strongest:
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: &two_ues
      - {name: ue1, position_m: [55.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}
      - {name: ue2, position_m: [-50.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}
    sensing: {max_detections: 1}
  ula_2ue_cone:
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: *two_ues
    sensing: {max_detections: 1}
    tracker: {azimuth_model: cone}
  upa_2ue_strongest:
    ues: *two_ues
    sensing: {max_detections: 1}
  ula_2ue_strongest_testbed:   # ula_2ue_strongest under the testbed profile (its twin)
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: *two_ues
    sensing: {max_detections: 1}
    impairments: {profile: testbed}
  upa_1ue_testbed_offset:
    impairments: {profile: testbed, timing_cpi_sigma_s: 0.0, timing_jitter_sigma_s: 0.0}
  upa_1ue_testbed_spread:
    impairments: {profile: testbed, timing_offset_s: 0.0, timing_jitter_sigma_s: 0.0}
  upa_1ue_testbed_jitter:
    impairments: {profile: testbed, timing_offset_s: 0.0, timing_cpi_sigma_s: 0.0}
  upa_1ue_no_clutter:   # no static paths, no deflation, no CFO: the echo alone plus noise
    channel: {num_static_taps: 0}
    impairments: {cfo_hz: 0.0}
    sensing: {clutter_rank: 0, cfo_compensation: false}

# Several cells in the street canyon (issue 22): one, two or three gNBs, each with its own UE,
# every pair of every cell fused in one tracker (centralised measurement fusion); one and four
# UAVs; ideal and testbed profiles. multicell_flat.yaml runs the same cells in the flat scene.
extends: nlos.yaml
campaign: multicell
description: >-
  1 / 2 / 3 cells (gNB + UE each) in the six-building street canyon, 1 and 4 UAVs, 10 seeds,
  ideal and testbed profiles; one tracker fusing every pair of every cell.
seeds: [1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010]
notes:
  cells: >-
    Cell 1 is the paper's gNB (-75, 0, 10) with its UE at (55, 0, 1.5): in the canyon it sees the
    x = 27 m transit in 25 % of its CPIs (the street's opening between b4/b6 and b2/b5). The
    further cells come from a greedy site search by geometry alone (no tracking metric read;
    isac_cli/families/multicell/design.py: python -m isac_cli.families.multicell.design): over
    40 gNB x 40 UE grid sites, a candidate needs a direct gNB-UE path (the timing reference, and
    the static component rank-1 deflation removes: without one the deflation takes the echo
    itself); it covers a CPI when its echo is observable with excess range inside the gate and
    |range rate| above one Doppler cell; the most covering candidate wins, ties by the mean
    horizontal position bound. Cell 2: gNB (24, 45, 10) looking south down the cross street the
    transit follows (yaw -86.2 deg), UE (24, -45, 1.5); cells 1 + 2 cover 96.9 % of the transit,
    bound 25.0 m. Cell 3: gNB (24, 58, 10), UE (24, 0, 1.5) under the transit's centre; 100 %,
    bound 16.2 m. In the cross street the transit runs along each pair's baseline, where excess
    range hardly changes with y: the bound is geometry, not noise. Cells do not hear each
    other's UEs (no inter-cell interference is modelled).
  sensing: >-
    The several-echo sensing of multi_uav.yaml (Hann range window, NMS of one windowed main lobe,
    13 range x 4 Doppler bins) for one UAV and four alike, so the two are comparable.
  tracker: >-
    The paper's 2-D EKF (55 m height prior) with unique identities; its measurements from every
    pair of every cell in one update, each pair through its own bistatic model in its gNB's
    array frame. The track_fusion configurations run one tracker per cell and fuse their tracks
    by covariance intersection instead (the alternative of per-cell trackers).
num_cpi: 64
sensing: {range_window: hann, nms_range_radius_bins: 13, nms_doppler_radius_bins: 4, rd_snapshot_cpis: []}
tracker: {id_policy: unique}
metrics:
  families: [measurement, tracking, multi_target, multicell, gdop]
configurations:
  # the paper's detector (OS-CFAR at its empirical alpha = 1): every occluded CPI of a pair
  # carries the report's 16 noise peaks
  canyon_1cell: {}
  canyon_2cells:
    cells:
      - &cell2
        gnb: {name: gnb2, position_m: [24.0, 45.0, 10.0], yaw_deg: -86.2,
              array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
        ues: [{name: ue2, position_m: [24.0, -45.0, 1.5], comb_offset: 0, cyclic_shift: 0}]
  canyon_3cells:
    cells:
      - *cell2
      - &cell3
        gnb: {name: gnb3, position_m: [24.0, 58.0, 10.0], yaw_deg: -87.0,
              array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
        ues: [{name: ue3, position_m: [24.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}]
  # the OS-CFAR at its closed-form threshold for P_FA = 1e-4 (no learned offset)
  canyon_1cell_cf: {sensing: &cf {cfar: {threshold_mode: closed_form}}}
  canyon_2cells_cf: {cells: [*cell2], sensing: *cf}
  canyon_3cells_cf: {cells: [*cell2, *cell3], sensing: *cf}
  # four UAVs (multi_uav.yaml's n4 scene)
  canyon_1cell_n4_cf:
    sensing: *cf
    targets: &n4
      - {name: uav1, rcs: {kind: explicit, rcs_dbsm: 13.9},
         trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}}
      - {name: uav2, rcs: {kind: explicit, rcs_dbsm: 13.9},
         trajectory: {kind: transit, start_m: [-29.2, -16.5, 56.8], end_m: [52.6, -38.7, 56.8], speed_mps: 2.067}}
      - {name: uav3, rcs: {kind: explicit, rcs_dbsm: 13.9},
         trajectory: {kind: transit, start_m: [27.7, 44.6, 61.9], end_m: [-40.4, 51.1, 61.9], speed_mps: 1.668}}
      - {name: uav4, rcs: {kind: explicit, rcs_dbsm: 13.9},
         trajectory: {kind: transit, start_m: [18.3, -48.7, 58.9], end_m: [-12.2, 24.7, 58.9], speed_mps: 1.938}}
  canyon_2cells_n4_cf: {cells: [*cell2], sensing: *cf, targets: *n4}
  canyon_3cells_n4_cf: {cells: [*cell2, *cell3], sensing: *cf, targets: *n4}
  # the testbed impairment profile (isac_cli/config/profiles/testbed.yaml)
  canyon_1cell_cf_testbed: {sensing: *cf, impairments: &tb {profile: testbed}}
  canyon_2cells_cf_testbed: {cells: [*cell2], sensing: *cf, impairments: *tb}
  canyon_3cells_cf_testbed: {cells: [*cell2, *cell3], sensing: *cf, impairments: *tb}
  canyon_1cell_n4_cf_testbed: {sensing: *cf, targets: *n4, impairments: *tb}
  canyon_2cells_n4_cf_testbed: {cells: [*cell2], sensing: *cf, targets: *n4, impairments: *tb}
  canyon_3cells_n4_cf_testbed: {cells: [*cell2, *cell3], sensing: *cf, targets: *n4, impairments: *tb}
  # track_fusion: one tracker per cell, their tracks fused by covariance intersection
  canyon_2cells_cf_ci: {cells: [*cell2], sensing: *cf, tracker: &ci {id_policy: unique, fusion: {kind: covariance_intersection}}}
  canyon_3cells_cf_ci: {cells: [*cell2, *cell3], sensing: *cf, tracker: *ci}
  canyon_2cells_n4_cf_ci: {cells: [*cell2], sensing: *cf, targets: *n4, tracker: *ci}
  canyon_3cells_n4_cf_ci: {cells: [*cell2, *cell3], sensing: *cf, targets: *n4, tracker: *ci}
  canyon_2cells_cf_ci_testbed: {cells: [*cell2], sensing: *cf, tracker: *ci, impairments: *tb}
  canyon_3cells_cf_ci_testbed: {cells: [*cell2, *cell3], sensing: *cf, tracker: *ci, impairments: *tb}
  canyon_2cells_n4_cf_ci_testbed: {cells: [*cell2], sensing: *cf, targets: *n4, tracker: *ci, impairments: *tb}
  canyon_3cells_n4_cf_ci_testbed: {cells: [*cell2, *cell3], sensing: *cf, targets: *n4, tracker: *ci, impairments: *tb}

# The cells of multicell.yaml in the flat scene (issue 22): every pair sees the whole transit, so
# what a further cell adds here is geometry (the position bound), not visibility.
extends: multicell.yaml
campaign: multicell_flat
description: 1 / 2 / 3 cells of multicell.yaml in the flat dry-ground scene, 1 and 4 UAVs, 10 seeds.
scene: ../scenes/flat_los.yaml
configurations:
  # the paper's detector (OS-CFAR at its empirical alpha = 1): every occluded CPI of a pair
  # carries the report's 16 noise peaks
  flat_1cell: {}
  flat_2cells:
    cells:
      - &cell2
        gnb: {name: gnb2, position_m: [24.0, 45.0, 10.0], yaw_deg: -86.2,
              array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
        ues: [{name: ue2, position_m: [24.0, -45.0, 1.5], comb_offset: 0, cyclic_shift: 0}]
  flat_3cells:
    cells:
      - *cell2
      - &cell3
        gnb: {name: gnb3, position_m: [24.0, 58.0, 10.0], yaw_deg: -87.0,
              array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
        ues: [{name: ue3, position_m: [24.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}]
  # the OS-CFAR at its closed-form threshold for P_FA = 1e-4 (no learned offset)
  flat_1cell_cf: {sensing: &cf {cfar: {threshold_mode: closed_form}}}
  flat_2cells_cf: {cells: [*cell2], sensing: *cf}
  flat_3cells_cf: {cells: [*cell2, *cell3], sensing: *cf}
  # four UAVs (multi_uav.yaml's n4 scene)
  flat_1cell_n4_cf:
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
  flat_2cells_n4_cf: {cells: [*cell2], sensing: *cf, targets: *n4}
  flat_3cells_n4_cf: {cells: [*cell2, *cell3], sensing: *cf, targets: *n4}
  # the testbed impairment profile (isac_cli/config/profiles/testbed.yaml)
  flat_1cell_cf_testbed: {sensing: *cf, impairments: &tb {profile: testbed}}
  flat_2cells_cf_testbed: {cells: [*cell2], sensing: *cf, impairments: *tb}
  flat_3cells_cf_testbed: {cells: [*cell2, *cell3], sensing: *cf, impairments: *tb}
  flat_1cell_n4_cf_testbed: {sensing: *cf, targets: *n4, impairments: *tb}
  flat_2cells_n4_cf_testbed: {cells: [*cell2], sensing: *cf, targets: *n4, impairments: *tb}
  flat_3cells_n4_cf_testbed: {cells: [*cell2, *cell3], sensing: *cf, targets: *n4, impairments: *tb}

# Elevation sensing with a 2x4 planar array (paper Appendix "Elevation sensing with a planar
# array"): the flat-LOS transit through the full pipeline with a vertical aperture at the gNB
# and a 3-D EKF that estimates altitude online (no height prior).
extends: flat_los.yaml
campaign: upa
description: >-
  2x4 UPA (4 columns along y, 2 rows along z, lambda/2) at the gNB, single UE SRS port, 3-D EKF;
  the 4-element ULA with the same 3-D tracker as the reference row. Same seeds and stack as
  campaigns/multistatic.yaml, so its cells are these runs (paired by construction).
seeds: [1001, 1002, 1003, 1004, 1005]
notes:
  rcs: >-
    0 dBsm, the small-UAV operating point of the paper's live altitude campaigns ("UAV RCS scaled
    to 0 dBsm"); the paper's UPA and multistatic live figures share one stack, so both campaigns
    use it.
  gate: >-
    The range gate is the multistatic stack's 200 m (campaigns/multistatic.yaml): the paper's UPA
    runs are the UPA/1-UE cell of its multistatic table, so the stack is identical. The canonical
    85 m single-pair gate is campaigns/altitude_mechanisms.yaml's gate85.
  init: >-
    The 3-D initiator needs an altitude when a report has no elevation (the ULA rows): 40 m with
    a 20 m std, 15 m below the 55 m truth, so a configuration that cannot observe height cannot
    score by starting on the truth. With a UPA the first detection's elevation fixes it.
  profiles: >-
    testbed and ula_testbed are baseline and ula under the testbed impairment profile
    (isac_cli/config/profiles/testbed.yaml), their profile twins: `render-tex --profile testbed`
    (the default) renders them, `--profile ideal` the rows above.
  split: >-
    Endfire / broadside segments of the transit (metric family upa_angles): broadside is
    |azimuth| < 5 deg at the gNB (|y| < 8.9 m), endfire |azimuth| >= 15 deg (|y| >= 27.3 m, the
    transit ends). The metrics configuration has no field for family parameters, so the bounds
    are isac_cli/studies/upa.py ANGLE_SPLIT and this note states them.
gnb:
  array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}
targets:
  - name: uav1
    trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}
    rcs: {kind: explicit, rcs_dbsm: 0.0}
sensing:
  range_gate_m: [0.0, 200.0]
  rd_snapshot_cpis: []
tracker:
  kind: 3d
  use_elevation: true
  sigma_elevation_deg: 9.0
  init_height_m: 40.0
  init_height_std_m: 20.0
metrics:
  families: [measurement, tracking, upa_angles, upa_coherence, altitude]
configurations:
  baseline: {}
  ula:                  # reference: the 4-element azimuth-only ULA, same 3-D tracker
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
  testbed:              # baseline under the testbed impairment profile (its profile twin)
    impairments: {profile: testbed}
  ula_testbed:
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    impairments: {profile: testbed}

# Coverage in the street canyon (issue 21): the paper's transit (x = 27 m, y -40 -> 42 m, 2 m/s)
# at UAV altitudes 30-120 m under a gNB mounted at 10, 25 or 40 m; LOS visibility and P_D per
# cell of the grid (metric family coverage, figure coverage_heatmap, coverage_numbers.tex).
extends: nlos.yaml
campaign: coverage
description: Street canyon, gNB height 10 / 25 / 40 m x UAV altitude 30 / 50 / 70 / 90 / 120 m, 3 seeds.
seeds: [1001, 1002, 1003]
notes:
  gate: >-
    The range gate is 200 m (the multistatic campaign's): at 120 m altitude under a 40 m gNB
    the transit's excess range reaches ~140 m, beyond the paper's 85 m gate, and the grid must
    not confuse leaving the gate with losing the line of sight.
  rcs: >-
    The paper's 13.9 dBsm at every cell: P_D falls with range as the echo weakens; the heat-map
    shows visibility and detection together, not detection at a fixed SNR.
  profile: The ideal profile (coverage is a property of the geometry and the link budget).
sensing: {range_gate_m: [0.0, 200.0], rd_snapshot_cpis: []}
metrics:
  families: [coverage]
configurations:
  g10_u30: {gnb: {position_m: [-75.0, 0.0, 10.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 30.0], end_m: [27.0, 42.0, 30.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g10_u50: {gnb: {position_m: [-75.0, 0.0, 10.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 50.0], end_m: [27.0, 42.0, 50.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g10_u70: {gnb: {position_m: [-75.0, 0.0, 10.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 70.0], end_m: [27.0, 42.0, 70.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g10_u90: {gnb: {position_m: [-75.0, 0.0, 10.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 90.0], end_m: [27.0, 42.0, 90.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g10_u120: {gnb: {position_m: [-75.0, 0.0, 10.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 120.0], end_m: [27.0, 42.0, 120.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g25_u30: {gnb: {position_m: [-75.0, 0.0, 25.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 30.0], end_m: [27.0, 42.0, 30.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g25_u50: {gnb: {position_m: [-75.0, 0.0, 25.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 50.0], end_m: [27.0, 42.0, 50.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g25_u70: {gnb: {position_m: [-75.0, 0.0, 25.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 70.0], end_m: [27.0, 42.0, 70.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g25_u90: {gnb: {position_m: [-75.0, 0.0, 25.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 90.0], end_m: [27.0, 42.0, 90.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g25_u120: {gnb: {position_m: [-75.0, 0.0, 25.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 120.0], end_m: [27.0, 42.0, 120.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g40_u30: {gnb: {position_m: [-75.0, 0.0, 40.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 30.0], end_m: [27.0, 42.0, 30.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g40_u50: {gnb: {position_m: [-75.0, 0.0, 40.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 50.0], end_m: [27.0, 42.0, 50.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g40_u70: {gnb: {position_m: [-75.0, 0.0, 40.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 70.0], end_m: [27.0, 42.0, 70.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g40_u90: {gnb: {position_m: [-75.0, 0.0, 40.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 90.0], end_m: [27.0, 42.0, 90.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}
  g40_u120: {gnb: {position_m: [-75.0, 0.0, 40.0]}, targets: [{name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 120.0], end_m: [27.0, 42.0, 120.0], speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]}

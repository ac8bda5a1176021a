campaign: smoke_2cells
scene: ../../scenes/flat_los.yaml
seeds: [7]
ues:
  - {name: ue1, position_m: [55.0, 0.0, 1.5]}
cells:
  - gnb: {name: gnb2, position_m: [60.0, 40.0, 10.0], yaw_deg: 180.0}
    ues: [{name: ue2, position_m: [60.0, -40.0, 1.5]}]
targets:
  - name: uav1
    trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
num_cpi: 6
impairments: {cfo_hz: 1.5}
configurations:
  baseline: {}
  ci: {tracker: {fusion: {kind: covariance_intersection}}}

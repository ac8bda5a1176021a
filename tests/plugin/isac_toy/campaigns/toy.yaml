campaign: toy
scene: flat.yaml
seeds: [7]
ues:
  - {name: ue1, position_m: [55.0, 0.0, 1.5]}
targets:
  - name: uav1
    trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
num_cpi: 4
metrics: {families: [measurement, toy_peak]}
configurations:
  baseline: {}

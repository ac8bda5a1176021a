# Bistatic angle (issue 21): one short transit through (0, 0, 40) m, the UE moved on a ground circle
# of 58 m radius around it so that both echo path lengths stay fixed at its centre (gNB-target 80.8 m, target-UE
# 69.6 m; explicit RCS -20 dBsm): the echo SNR is the same in every configuration while the bistatic angle
# at the target sweeps 12-125 deg. P_D and range / range-rate / azimuth errors against the
# bistatic angle, separated from range (families measurement and coverage, figure bistatic_angle).
extends: flat_los.yaml
campaign: bistatic_angle
description: Fixed echo path lengths, UE at 0-180 deg around the target, bistatic angle 12-125 deg; 5 seeds.
seeds: [1001, 1002, 1003, 1004, 1005]
notes:
  range: >-
    The circle of UE positions the scene's +-60 m boundary admits gives 12-125 deg, not the
    20-160 deg the issue names: forward scatter beyond ~125 deg needs the UE farther out or the
    target lower, and the bistatic range rate, at most 2 |v| cos(beta/2), falls towards the
    clutter removal's zero-Doppler blind zone there in any case.
  motion: >-
    The UAV flies 8 s through (0, 0, 40) m along the bistatic bisector, towards both ends, at the
    speed that gives a closing bistatic range rate of +1.0 m/s in every configuration
    (|v| = 1 / (2 cos(beta/2)): 0.50-1.08 m/s): the Doppler is the same too, so the bistatic
    angle is the only thing that changes. Over the 12 CPIs the excess range closes by 7.7 m and
    the path lengths by under 6 %.
  gate: The range gate is 200 m (excess ranges 11-136 m).
  rcs: >-
    -20 dBsm, the order of a small quadcopter's, so that the echo sits near 15 dB after
    integration (the paper's 13.9 dBsm at these ranges gives 47 dB, where nothing depends on
    anything). The detections' SNR stays within 14.4-15.2 dB over the sweep.
num_cpi: 12
sensing: {range_gate_m: [0.0, 200.0], rd_snapshot_cpis: []}
metrics:
  families: [measurement, coverage]
configurations:
  phi180: {ues: [{name: ue1, position_m: [-58.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}], targets: [{name: uav1, trajectory: {kind: transit, start_m: [1.7804, -0.0, 40.9343], end_m: [-1.7804, 0.0, 39.0657], speed_mps: 0.502651}, rcs: {kind: explicit, rcs_dbsm: -20.0}}]}
  phi150: {ues: [{name: ue1, position_m: [-50.229, 29.0, 1.5], comb_offset: 0, cyclic_shift: 0}], targets: [{name: uav1, trajectory: {kind: transit, start_m: [1.7597, -0.4443, 40.9859], end_m: [-1.7597, 0.4443, 39.0141], speed_mps: 0.516354}, rcs: {kind: explicit, rcs_dbsm: -20.0}}]}
  phi120: {ues: [{name: ue1, position_m: [-29.0, 50.229, 1.5], comb_offset: 0, cyclic_shift: 0}], targets: [{name: uav1, trajectory: {kind: transit, start_m: [1.6896, -0.9063, 41.1612], end_m: [-1.6896, 0.9063, 38.8388], speed_mps: 0.560389}, rcs: {kind: explicit, rcs_dbsm: -20.0}}]}
  phi090: {ues: [{name: ue1, position_m: [0.0, 58.0, 1.5], comb_offset: 0, cyclic_shift: 0}], targets: [{name: uav1, trajectory: {kind: transit, start_m: [1.5405, -1.3824, 41.5338], end_m: [-1.5405, 1.3824, 38.4662], speed_mps: 0.644051}, rcs: {kind: explicit, rcs_dbsm: -20.0}}]}
  phi060: {ues: [{name: ue1, position_m: [29.0, 50.229, 1.5], comb_offset: 0, cyclic_shift: 0}], targets: [{name: uav1, trajectory: {kind: transit, start_m: [1.2507, -1.7628, 42.2585], end_m: [-1.2507, 1.7628, 37.7415], speed_mps: 0.78153}, rcs: {kind: explicit, rcs_dbsm: -20.0}}]}
  phi030: {ues: [{name: ue1, position_m: [50.229, 29.0, 1.5], comb_offset: 0, cyclic_shift: 0}], targets: [{name: uav1, trajectory: {kind: transit, start_m: [0.7729, -1.5559, 43.4528], end_m: [-0.7729, 1.5559, 36.5472], speed_mps: 0.966313}, rcs: {kind: explicit, rcs_dbsm: -20.0}}]}
  phi000: {ues: [{name: ue1, position_m: [58.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}], targets: [{name: uav1, trajectory: {kind: transit, start_m: [0.4415, 0.0, 44.2815], end_m: [-0.4415, 0.0, 35.7185], speed_mps: 1.076039}, rcs: {kind: explicit, rcs_dbsm: -20.0}}]}

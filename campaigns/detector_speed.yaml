# Detection probability versus UAV crossing speed (paper Appendix Detector characterization,
# "Detection probability versus speed"): the operating transit at v_y in {1.5, 2, 3, 5} m/s, the
# channel regenerated at each speed, each run sized to the full transit.
extends: flat_los.yaml
campaign: detector_speed
description: Flat-LOS transit at v_y = 1.5, 2, 3, 5 m/s, 5 seeds, calibrated OS-CFAR.
seeds: [1001, 1002, 1003, 1004, 1005]
profile_twins: [testbed]   # every configuration again under the testbed profile as <name>_testbed (issue 23)
twin_overrides:   # each twin's CFAR offset is learned on its own profile's target-absent seeds 2001-2004
  testbed: {sensing: {cfar: {offset_db: -2.870}}}   # isac calibrate cfar --profile testbed (threshold 5.40 dB)
notes:
  target: >-
    The paper's speed study uses the 3 m sphere at the operating echo level: the flat_los target
    (+13.9 dBsm, explicit), not the appendix's +0 dBsm ladder point.
  cpis: >-
    num_cpi is left unset, so each run spans the whole 82 m transit: floor(82 / v / 0.64 s) =
    85, 64, 42 and 25 CPIs at 1.5, 2, 3 and 5 m/s.
  threshold: >-
    Calibrated OS-CFAR with the offset learned on the target-absent seeds 2001-2004 of
    campaigns/detector_pfa.yaml; v2 is the flat_los configuration "calibrated" (same channel,
    sensing and seeds: its sensing stage is shared from the cache).
sensing:
  cfar:
    threshold_mode: calibrated
    offset_db: -2.820              # learned: campaigns/detector_pfa.yaml (seeds 2001-2004)
    calibration_seeds: [2001, 2002, 2003, 2004]
metrics:
  families: [detector_pd]
configurations:
  v1p5:
    targets:
      - {name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 1.5},
         rcs: &rcs {kind: explicit, rcs_dbsm: 13.9}}
  v2:
    targets:
      - {name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0},
         rcs: *rcs}
  v3:
    targets:
      - {name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 3.0},
         rcs: *rcs}
  v5:
    targets:
      - {name: uav1, trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 5.0},
         rcs: *rcs}

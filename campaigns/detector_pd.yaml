# Detection probability on the flat-LOS operating transit versus target RCS (paper Appendix
# Detector characterization, "Detection probability versus echo SNR" and "... versus range").
extends: flat_los.yaml
campaign: detector_pd
description: Flat-LOS transit, RCS ladder -20..+20 dBsm, calibrated OS-CFAR; deflation-rank sweep at 0 dBsm.
seeds: [1001, 1002, 1003]
profile_twins: [testbed]   # every configuration again under the testbed profile as <name>_testbed (issue 23)
twin_overrides:   # each twin's CFAR offset is learned on its own profile's target-absent seeds 2001-2004
  testbed: {sensing: {cfar: {offset_db: -2.870}}}   # isac calibrate cfar --profile testbed (threshold 5.40 dB)
notes:
  levels: >-
    One configuration per RCS level. The analytic tracer renders the echo with the bistatic radar
    equation at the stated rcs_dbsm, so "scaling the echo by g" is stating the RCS; the
    detector_pd family inverts the radar equation on the emulator's echo taps
    (rendered_rcs_dbsm) and tests/test_detector.py checks each level lands on its request to
    0.1 dB.
  operating_point: >-
    The appendix's operating point is +0 dBsm (configuration rcs_0); the flat_los campaign's
    3 m sphere is +13.9 dBsm (DESIGN.md, known ambiguities). P_D versus excess range is read at
    +0 dBsm; "high-SNR levels" are the two above it (+10, +20 dBsm).
  threshold: >-
    Calibrated OS-CFAR: closed-form alpha_OS(1e-4) times the offset learned on the
    target-absent seeds 2001-2004 of campaigns/detector_pfa.yaml (two-step procedure in its
    notes). The value below must equal that campaign's offset_db.
  rank_sweep: >-
    rank0_rcs_0 and rank2_rcs_0 repeat the operating point at clutter-deflation rank K_c = 0 and 2
    (rcs_0 is K_c = 1) for the echo-cell SNR sweep. These three export the 512 cells of largest
    raw CFAR margin per CPI (sensing.export_candidates); the echo-cell SNR of the sweep
    (cell_snr_db) is the best on-target cell among them, independent of NMS, keep-strongest and
    the threshold: at K_c = 0 the clutter ridge wins those and no reported detection is on target.
    Every RCS level exports them too, so the ladder's echo-cell SNR (CAMPpdSnrSpan, the
    snr_compression / snr_not_monotonic signatures) is defined at a threshold no echo reaches;
    echo_snr_db (the on-target reported detection) is kept beside it.
sensing:
  cfar:
    threshold_mode: calibrated
    offset_db: -2.820              # learned: campaigns/detector_pfa.yaml (seeds 2001-2004)
    calibration_seeds: [2001, 2002, 2003, 2004]
  rd_snapshot_cpis: []
metrics:
  families: [detector_pd]
configurations:
  rcs_m20:
    targets:
      - name: uav1
        trajectory: &transit {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}
        rcs: {kind: explicit, rcs_dbsm: -20.0}
    sensing: {export_candidates: 512}
  rcs_m10:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: -10.0}}]
    sensing: {export_candidates: 512}
  rcs_0:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: 0.0}}]
    sensing: {export_candidates: 512}
  rcs_p10:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: 10.0}}]
    sensing: {export_candidates: 512}
  rcs_p20:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: 20.0}}]
    sensing: {export_candidates: 512}
  rank0_rcs_0:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: 0.0}}]
    sensing: {clutter_rank: 0, export_candidates: 512}
  rank2_rcs_0:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: 0.0}}]
    sensing: {clutter_rank: 2, export_candidates: 512}

# Mechanism selection by falsification (issue 23 part 2): the RCS ladder of campaigns/detector_pd.yaml
# (-20 / -10 / +10 / +20 dBsm; +0 dBsm is mechanisms_rank.yaml's rcs_0) under the testbed profile and
# each candidate mechanism profile, for the signature rows that read the ladder (snr_compression,
# snr_not_monotonic in isac_cli/families/testbed/signatures.yaml).
extends: detector_pd.yaml
campaign: mechanisms_ladder
description: RCS ladder (-20..+20 dBsm) under the testbed profile and each candidate mechanism profile.
profile_twins: [testbed, cand_jitter, cand_phase, cand_cfo, cand_drift, cand_capture, cand_speckle, cand_speckle_cpi]
twin_overrides:   # like for like: every candidate at the ideal receiver's learned CFAR offset (detector_pd's
  testbed: {sensing: {cfar: {offset_db: -2.820}}}   # testbed twin has the testbed's own, -2.870 dB)
configurations:
  rcs_m20:
    targets: [{name: uav1, trajectory: &transit {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0],
                                                  speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: -20.0}}]
    sensing: {export_candidates: 512}
  rcs_m10:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: -10.0}}]
    sensing: {export_candidates: 512}
  rcs_p10:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: 10.0}}]
    sensing: {export_candidates: 512}
  rcs_p20:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: 20.0}}]
    sensing: {export_candidates: 512}

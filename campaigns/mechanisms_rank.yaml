# Mechanism selection by falsification (issue 23 part 2): the deflation-rank sweep of
# campaigns/detector_pd.yaml (+0 dBsm, calibrated OS-CFAR, K_c = 0 / 1 / 2) under the testbed
# profile and under each candidate profile (isac_cli/config/profiles/cand_*.yaml). With
# mechanisms_flat.yaml and mechanisms_canyon.yaml it carries every signature row of
# isac_cli/families/testbed/signatures.yaml; `isac signatures --candidates` scores each candidate.
extends: detector_pd.yaml
campaign: mechanisms_rank
description: Deflation-rank sweep at +0 dBsm under the testbed profile and each candidate mechanism profile.
profile_twins: [testbed, cand_jitter, cand_phase, cand_cfo, cand_drift, cand_capture, cand_speckle, cand_speckle_cpi]
twin_overrides:   # like for like: every candidate at the ideal receiver's learned CFAR offset (detector_pd's
  testbed: {sensing: {cfar: {offset_db: -2.820}}}   # testbed twin has the testbed's own, -2.870 dB)
configurations:
  rcs_0:
    targets: [{name: uav1, trajectory: &transit {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0],
                                                  speed_mps: 2.0}, rcs: {kind: explicit, rcs_dbsm: 0.0}}]
    sensing: {export_candidates: 512}
  rank0_rcs_0:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: 0.0}}]
    sensing: {clutter_rank: 0, export_candidates: 512}
  rank2_rcs_0:
    targets: [{name: uav1, trajectory: *transit, rcs: {kind: explicit, rcs_dbsm: 0.0}}]
    sensing: {clutter_rank: 2, export_candidates: 512}

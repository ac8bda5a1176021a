# The deflation-rank sweep of the detector characterization under the testbed impairment profile:
# the signature its per-occasion timing jitter is calibrated on (echo-cell SNR 17 dB at K_c = 1,
# paper App. Detector characterization, l.2255-2257) and the two it predicts (K_c = 0 and 2;
# the paper states 32 and 15 dB). Same transit, +0 dBsm operating point, seeds and calibrated
# OS-CFAR as campaigns/detector_pd.yaml, whose rcs_0 / rank0_rcs_0 / rank2_rcs_0 are the ideal
# profile's values of the same three configurations.
extends: detector_pd.yaml
campaign: testbed_rank
description: Deflation-rank sweep K_c = 0/1/2 at +0 dBsm under the testbed impairment profile.
impairments: {profile: testbed}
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

# Multistatic geometry (paper Appendix "Multistatic geometry"): one gNB receiver, two UEs on
# distinct SRS combs, each pair's CPI accumulated independently, the pair id carried from the
# gNB through the SM-SENS report to the xApp's 3-D EKF. Rows ULA/1 UE, ULA/2 UE, UPA/1 UE of
# the paper's table, and the hybrid UPA/2 UE the paper could not measure.
extends: upa.yaml
campaign: multistatic
description: >-
  ULA or 2x4 UPA, one or two UEs (UE2 on the gNB side of the transit, strong GDOP), 200 m
  range gate, 0 dBsm UAV, 3-D EKF without height prior; same seeds and stack as campaigns/upa.yaml.
seeds: [1001, 1002, 1003, 1004, 1005]
notes:
  ue2: >-
    UE2 at (-50, 0, 1.5) m: across the transit from UE1, 25 m in front of the gNB, so its
    bistatic ellipsoid's normal at the UAV (u_G + u_U2, close to 2 u_G) crosses UE1's (mostly
    vertical) steeply; excess range 179-195 m along the transit, hence the 200 m gate. A UE2
    literally behind the gNB (x < -75 m, inside the scene) needs a gate of at least 211 m for this
    transit (223 m on the gNB-UE1 line).
  gate: >-
    200 m for every row: the rows differ only in the receive array and the number of
    transmitters (one gate per sensing stage; per-pair gates are not a configuration field).
  mechanism: >-
    The *_strongest configurations report only the strongest detection of each pair and CPI
    (sensing.max_detections: 1): the rows above admit every peak within 20 dB of it
    (keep_within_db) at the empirical threshold alpha = 1, about 0.5 noise peaks per pair and
    CPI at 0 dBsm, and a 3-D track whose height is poorly observed lets them in. ula_1ue_init55
    restarts ula_1ue_strongest's tracker at the true altitude (tracker only, same detections):
    an unobservable height ends where it starts. ula_2ue_cone uses the ULA's own cone-angle
    bearing model asin(u_y) (tracker only).
metrics:
  families: [measurement, tracking, upa_angles, altitude]
configurations:
  ula_1ue:              # A: baseline, azimuth-only ULA, one UE (= upa/ula)
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
  ula_2ue:              # B: second UE, range diversity
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: &two_ues
      - {name: ue1, position_m: [55.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}
      - {name: ue2, position_m: [-50.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}
  upa_1ue: {}           # C: vertical aperture (= upa/baseline)
  upa_2ue:              # D: hybrid, beyond the paper
    ues: *two_ues
  ula_1ue_strongest:    # mechanism: the strongest detection only (see notes.mechanism)
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    sensing: {max_detections: 1}
  ula_1ue_init55:       # mechanism: ula_1ue_strongest's detections, tracker started at the truth
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    sensing: {max_detections: 1}
    tracker: {init_height_m: 55.0}
  ula_2ue_strongest:
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: *two_ues
    sensing: {max_detections: 1}
  ula_2ue_cone:         # mechanism: ula_2ue_strongest with the cone-angle bearing model
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: *two_ues
    sensing: {max_detections: 1}
    tracker: {azimuth_model: cone}

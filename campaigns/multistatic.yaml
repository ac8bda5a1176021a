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
    200 m for every row of the paper's table: the rows differ only in the receive array and the
    number of transmitters. ula_2ue_pairgate gives each pair its own gate
    (sensing.pair_range_gates_m): UE1's path needs only the canonical 85 m, so the 200 m that UE2
    needs no longer admits UE1's noise peaks beyond 85 m into a track whose height is poorly
    conditioned.
  profiles: >-
    The *_testbed configurations are the four cells under the testbed impairment profile, their
    profile twins (`render-tex --profile testbed`, the default, renders them). The mechanisms
    behind the rows are campaigns/altitude_mechanisms.yaml.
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
  # the four cells under the testbed impairment profile (isac_cli/config/profiles/testbed.yaml:
  # the OAI timing reference's -8 m bias, 2.3 m per-CPI spread and per-occasion jitter); render-tex
  # --profile testbed reads them as the cells' profile twins
  ula_2ue_pairgate:     # B with a gate per pair: UE1's canonical 85 m, UE2's 200 m (issue 23 part 4)
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: *two_ues
    sensing: {pair_range_gates_m: [[0.0, 85.0], [0.0, 200.0]]}
  ula_1ue_testbed:
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    impairments: {profile: testbed}
  ula_2ue_testbed:
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: *two_ues
    impairments: {profile: testbed}
  upa_1ue_testbed:
    impairments: {profile: testbed}
  upa_2ue_testbed:
    ues: *two_ues
    impairments: {profile: testbed}
  ula_2ue_pairgate_testbed:
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: *two_ues
    sensing: {pair_range_gates_m: [[0.0, 85.0], [0.0, 200.0]]}
    impairments: {profile: testbed}

# Offline fusion proof (paper Appendix "Multistatic geometry", Fusion and Observability; Geometry
# dilution): the production 3-D EKF on analytic bistatic detections with white noise, 30 noise
# seeds per configuration (metric family fusion, isac_cli/studies/multistatic.py).
extends: multistatic.yaml
campaign: fusion
description: >-
  One pair without vertical aperture, two pairs with strong GDOP, a near-colinear UE2, the UPA
  alone, and the hybrid (two pairs + UPA) with either UE2; same transit, stack and start altitude.
seeds: [3001, 3002, 3003, 3004, 3005, 3006, 3007, 3008, 3009, 3010, 3011, 3012, 3013, 3014, 3015, 3016, 3017, 3018, 3019, 3020, 3021, 3022, 3023, 3024, 3025, 3026, 3027, 3028, 3029, 3030]
notes:
  harness: >-
    Each run is the harness of family fusion, computed by `isac aggregate` from the run's
    configuration and seed over the whole trajectory (num_cpi ignored). The executor's live run
    is one CPI long (num_cpi: 1) and is not read. Noise: white Gaussian with exactly the
    tracker's sigma_R, sigma_v, sigma_az (and sigma_el with the UPA), so the filter's R is the
    truth and a consistent filter has NEES 6.
  start: >-
    Every track starts at tracker.init_height_m = 40 m (15 m below the 55 m truth, std 20 m), the
    UPA's elevation notwithstanding.
  colinear: >-
    The weak-GDOP UE2 at (40, 5, 1.5) m: 15 m from UE1 towards the gNB, 5 m off the gNB-UE1
    baseline, inside the canonical 85 m gate (excess range 51-74 m) - the gate-compatible
    near-side placement. Its single-CPI height CRLB (sigma_R 8 m, sigma_az 9 deg, both pairs) is
    about five times that of the strong-GDOP UE2 at (-50, 0, 1.5) m.
num_cpi: 1
metrics:
  families: [fusion]
configurations:
  single_pair:          # one 3-D pair, ULA: no vertical aperture
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
  two_pair:             # + UE2, strong GDOP
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: &good
      - {name: ue1, position_m: [55.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}
      - {name: ue2, position_m: [-50.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}
  two_pair_colinear:    # + UE2, near-colinear (weak GDOP)
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: &weak
      - {name: ue1, position_m: [55.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}
      - {name: ue2, position_m: [40.0, 5.0, 1.5], comb_offset: 1, cyclic_shift: 4}
  upa_single_pair: {}   # the 2x4 UPA, one pair
  hybrid:               # two pairs + UPA
    ues: *good
  hybrid_colinear:      # two pairs (weak GDOP) + UPA
    ues: *weak

# Random transits, flat LOS (issue 21): 50 seeded random two-leg paths (kind: random, seeds
# 5000-5049) x 3 noise seeds through the paper's pipeline and tracker, so that "the tracking claim
# generalizes" is a distribution (median, 90th percentile of dx/dy RMSE, continuity, identities;
# figure random_transits, coverage_numbers.tex RND* macros) rather than one transit.
extends: flat_los.yaml
campaign: random_transits
description: 50 random 41 s two-leg paths at 55 m, 1.0-2.2 m/s, flat LOS; 3 seeds each.
seeds: [1001, 1002, 1003]
notes:
  paths: >-
    Each path: three points uniform in x [-40, 50] m, y [-45, 45] m at 55 m (above every
    building of the canyon, 50.9 m at most), legs >= 15 m, flown at the constant speed that takes
    41 s (64 CPIs), redrawn unless 1.0-2.2 m/s (twice 2.2 m/s stays inside the +-4.5 m/s
    unambiguous range rate). The same 50 paths fly in both scenes.
  altitude: >-
    At the paper's altitude, which is the 2-D tracker's 55 m height prior: the campaign asks
    whether the tracking claim holds for other paths, headings and speeds. Away from the prior
    it does not, by the hlow ablation's mechanism: the same 50 seeds drawn at 55-90 m gave a
    median dx RMSE of 41.7 m (90th percentile 68.9 m) in the flat scene (altitude_m: [55, 90]).
  gate: >-
    The range gate is 200 m: the box's corners put the excess range beyond the paper's 85 m, and
    leaving the gate is not what this campaign measures.
  tracker: The paper's tracker, unchanged.
num_cpi: 64
sensing: {range_gate_m: [0.0, 200.0], rd_snapshot_cpis: []}
metrics:
  families: [tracking]
configurations:
  p00:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5000
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p01:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5001
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p02:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5002
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p03:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5003
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p04:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5004
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p05:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5005
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p06:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5006
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p07:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5007
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p08:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5008
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p09:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5009
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p10:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5010
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p11:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5011
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p12:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5012
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p13:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5013
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p14:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5014
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p15:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5015
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p16:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5016
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p17:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5017
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p18:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5018
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p19:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5019
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p20:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5020
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p21:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5021
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p22:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5022
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p23:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5023
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p24:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5024
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p25:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5025
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p26:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5026
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p27:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5027
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p28:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5028
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p29:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5029
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p30:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5030
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p31:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5031
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p32:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5032
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p33:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5033
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p34:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5034
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p35:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5035
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p36:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5036
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p37:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5037
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p38:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5038
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p39:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5039
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p40:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5040
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p41:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5041
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p42:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5042
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p43:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5043
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p44:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5044
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p45:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5045
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p46:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5046
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p47:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5047
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p48:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5048
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}
  p49:
    targets:
    - name: uav1
      trajectory:
        kind: random
        seed: 5049
        duration_s: 41.0
        area_m:
        - [-40.0, 50.0]
        - [-45.0, 45.0]
        altitude_m: [55.0, 55.0]
        speed_mps: [1.0, 2.2]
        num_turns: 1
        min_leg_m: 15.0
      rcs: {kind: explicit, rcs_dbsm: 13.9}

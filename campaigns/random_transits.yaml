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
  # the same path box for every configuration; only the path's seed differs
  p00: {targets: [{name: uav1, rcs: &rcs {kind: explicit, rcs_dbsm: 13.9}, trajectory: &path {kind: random, seed: 5000,
       duration_s: 41.0, area_m: [[-40.0, 50.0], [-45.0, 45.0]], altitude_m: [55.0, 55.0], speed_mps: [1.0, 2.2],
       num_turns: 1, min_leg_m: 15.0}}]}
  p01: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5001}}]}
  p02: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5002}}]}
  p03: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5003}}]}
  p04: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5004}}]}
  p05: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5005}}]}
  p06: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5006}}]}
  p07: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5007}}]}
  p08: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5008}}]}
  p09: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5009}}]}
  p10: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5010}}]}
  p11: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5011}}]}
  p12: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5012}}]}
  p13: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5013}}]}
  p14: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5014}}]}
  p15: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5015}}]}
  p16: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5016}}]}
  p17: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5017}}]}
  p18: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5018}}]}
  p19: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5019}}]}
  p20: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5020}}]}
  p21: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5021}}]}
  p22: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5022}}]}
  p23: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5023}}]}
  p24: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5024}}]}
  p25: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5025}}]}
  p26: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5026}}]}
  p27: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5027}}]}
  p28: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5028}}]}
  p29: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5029}}]}
  p30: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5030}}]}
  p31: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5031}}]}
  p32: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5032}}]}
  p33: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5033}}]}
  p34: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5034}}]}
  p35: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5035}}]}
  p36: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5036}}]}
  p37: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5037}}]}
  p38: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5038}}]}
  p39: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5039}}]}
  p40: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5040}}]}
  p41: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5041}}]}
  p42: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5042}}]}
  p43: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5043}}]}
  p44: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5044}}]}
  p45: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5045}}]}
  p46: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5046}}]}
  p47: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5047}}]}
  p48: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5048}}]}
  p49: {targets: [{name: uav1, rcs: *rcs, trajectory: {<<: *path, seed: 5049}}]}

# Altitude-bias investigation (paper Appendix "Elevation sensing with a planar array",
# "Repeatability without unbiasedness": its UPA seeds settle 48.9-49.3 m against 55 m). Does this
# reproduction's UPA have a common bias, and which mechanism could produce the paper's? Metric
# family altitude_bias (isac_cli/studies/upa.py) on the ideal channel of the upa_offline stack.
extends: upa_offline.yaml
campaign: altitude_bias
description: >-
  Ideal-channel 2x4 UPA transit; the 3-D EKF's final height error with the reproduction's echo,
  with the echo's ground-reflected copy on the gNB leg (TM / TE, dry ground / concrete), with the
  tracker referenced to the array's bottom row, and with elevation-scale errors of -20..+10 %.
seeds: [1001]
notes:
  harness: >-
    As upa_offline: the study is computed by `isac aggregate` from the run's configuration over
    the whole trajectory; the one-CPI live run is not read. Noiseless: one seed, every difference
    between variants is the mechanism's.
  start: >-
    tracker.init_height_m is null: the track starts where the first detection's elevation puts
    it, so a bias is the mechanism's, not a slow convergence from a wrong start.
tracker: {init_height_m: null}
metrics:
  families: [altitude_bias]
configurations:
  baseline: {}

# The paper's statements about the testbed's behaviour (its text, not the held-out ?? values), one
# row each (issue 23 part 1); `isac signatures --profile P` evaluates them on the aggregated metrics.
#
# Fields: id; quote (the text's words); file and line (in the paper's LaTeX source, main.tex);
# section; family (the macro family whose runs carry the quantity; under a profile its twin is
# read) and metric; rule: one of
#   approx: V        |m - V| <= rel * |V|   (rel: ABOUT_REL for "about", STATED_REL for a stated value)
#   between: [lo, hi]
#   at_most_factor: {family, metric, factor}     m <= factor * (the other family's metric)
#   at_most: {family, metric}                    m <= the other family's metric
#   not_monotonic: {families: [F1, F2, ...]}     some step F_i -> F_i+1 of the ladder lowers m
#   span_below: {families: [...], axis: FIELD}   max - min of m over the ladder < that of the field
# A row whose metric no family reports is "not run" with the reason (nothing is guessed).
- id: range_bias
  quote: "the bistatic range estimate carries a consistent bias of about -8 m --- roughly one range cell"
  file: main.tex
  line: 1548
  section: Filter Consistency
  family: CAMPflat
  metric: range_bias_m
  rule: {approx: -8.0, rel: about}
- id: range_spread
  quote: "against a residual spread of only 2.3 m"
  file: main.tex
  line: 1550
  section: Filter Consistency
  family: CAMPflat
  metric: range_sd_m          # sqrt(RMSE^2 - bias^2) of the excess range
  rule: {approx: 2.3, rel: stated}
- id: single_peak
  quote: "so a single physical target yields a single detection per CPI"
  file: main.tex
  line: 1193
  section: Detection (NMS)
  family: CAMPflat
  metric: single_det_all_pct
  rule: {between: [50.0, 100.0]}
- id: multi_detection_cpis
  quote: "each of which we found could otherwise fragment a single physical target into several competing detections"
  file: main.tex
  line: 1575
  section: Detection and Tracking Performance
  family: CAMPflat
  metric: single_det_all_pct
  rule: {between: [0.0, 99.0]}   # some CPIs carry more than one detection (one in a hundred at least)
- id: canyon_collapse
  quote: "CFAR reports several detections per CPI instead of one and the single-detection rate collapses"
  file: main.tex
  line: 2433
  section: App. Street-Canyon
  family: CAMPnlos
  metric: single_det_all_pct
  rule: {at_most_factor: {family: CAMPflat, metric: single_det_all_pct, factor: 0.5}}
- id: snr_rank0
  quote: "echo-cell SNR falls from 32 to 17 to 15 dB at deflation rank 0, 1 and 2"
  file: main.tex
  line: 2256
  section: App. Detector characterization
  family: CAMPpdRankZero
  metric: cell_snr_db
  rule: {approx: 32.0, rel: stated}
- id: snr_rank1
  quote: "echo-cell SNR falls from 32 to 17 to 15 dB at deflation rank 0, 1 and 2"
  file: main.tex
  line: 2256
  section: App. Detector characterization
  family: CAMPpdOp
  metric: cell_snr_db
  rule: {approx: 17.0, rel: stated}
- id: snr_rank2
  quote: "echo-cell SNR falls from 32 to 17 to 15 dB at deflation rank 0, 1 and 2"
  file: main.tex
  line: 2256
  section: App. Detector characterization
  family: CAMPpdRankTwo
  metric: cell_snr_db
  rule: {approx: 15.0, rel: stated}
- id: dropout_rank
  quote: "this whole-CPI dropout is deflation-rank-independent (higher deflation rank makes it worse, not better)"
  file: main.tex
  line: 2047
  section: Future Work (Detector characterization)
  family: CAMPpdRankTwo
  metric: pd
  rule: {at_most: {family: CAMPpdOp, metric: pd}}
- id: azimuth_heavy_tail
  quote: "the heavy-tailed azimuth error of Section results"
  file: main.tex
  line: 1543
  section: Filter Consistency
  family: CAMPflat
  metric: azimuth_excess_kurtosis
  rule: {between: [1.0, .inf]}   # heavier tails than a Gaussian's (excess kurtosis 0)
- id: azimuth_below_prior
  quote: "the measured bearing error over a full transit (??) sits a little below it --- so the prior is appropriately conservative without being pessimistic"
  file: main.tex
  line: 745
  section: EKF xApp Integration (sigma_theta = 9 deg)
  family: CAMPflat
  metric: azimuth_rmse_deg
  rule: {between: [6.75, 9.0]}   # "a little below" the 9 deg prior: within ABOUT_REL (25 %) below it
- id: range_rate_broadside
  quote: "Doppler (b) is the exception, degrading toward broadside where the sign-mirror ambiguity is strongest"
  file: main.tex
  line: 1702
  section: Detection and Tracking Performance (Fig. err_angle)
  family: CAMPflat
  metric: range_rate_endfire_broadside_ratio
  rule: {between: [0.0, 1.0]}    # endfire/broadside mean |range-rate error| below 1
- id: snr_compression
  quote: "across the ?? dB of RCS spanned here the median measured echo-cell SNR moves by only ?? dB"
  file: main.tex
  line: 2253
  section: App. Detector characterization
  family: CAMPpdOp
  metric: cell_snr_db         # the echo-cell SNR of the rank rows, at every level of the ladder
  # the held-out span is not guessed: the row checks only that the SNR span is below the RCS span
  rule: {span_below: {families: [CAMPpdM20, CAMPpdM10, CAMPpdOp, CAMPpdP10, CAMPpdP20], axis: targets.0.rcs.rcs_dbsm}}
- id: snr_not_monotonic
  quote: "and it is not even monotonic in RCS"
  file: main.tex
  line: 2254
  section: App. Detector characterization
  family: CAMPpdOp
  metric: cell_snr_db
  rule: {not_monotonic: {families: [CAMPpdM20, CAMPpdM10, CAMPpdOp, CAMPpdP10, CAMPpdP20]}}
- id: continuity_shortfall
  quote: "so the baseline's 100 - ?? ~ 46 % continuity shortfall is not a detection problem but a track-management one"
  file: coast_bridging.tex    # \input by main.tex l.1790 (Sec. Track fragmentation)
  line: 14
  section: Track fragmentation (coast-bridging)
  family: CAMPflat
  metric: continuity_shortfall_pct   # 100 - track continuity [%]
  rule: {approx: 46.0, rel: about}
- id: bridged_shortfall
  quote: "the residual 100 - ?? ~ 12 % is track initiation and re-confirmation latency"
  file: main.tex
  line: 2059
  section: Future Work (Tracking)
  family: CAMPflatBridge
  metric: coasted_shortfall_pct      # 100 - coast-bridged continuity [%]
  rule: {approx: 12.0, rel: about}
- id: range_rmse_cell
  quote: "sits at about one 8.0 m resolution cell of (eq. dr) --- slightly above it"
  file: main.tex
  line: 1676
  section: Detection and Tracking Performance (measurement accuracy)
  family: CAMPflat
  metric: range_rmse_m        # the excess-range RMSE (CAMPflatRangeR)
  rule: {between: [8.0, 10.0]}   # at or above one cell, by less than "about" allows (ABOUT_REL)
- id: range_rate_rmse
  quote: "the range-rate error over a full transit is 0.89 m/s (N=5), about six times the one-Doppler-cell 0.14 m/s"
  file: main.tex
  line: 1538
  section: Filter Consistency
  family: CAMPflat
  metric: range_rate_rmse_mps
  rule: {approx: 0.89, rel: stated}
- id: nis_below_three
  quote: "NIS averages ?? against an expected 3 --- ??, indicating that the assumed measurement covariance is if anything too large"
  file: main.tex
  line: 1529
  section: Filter Consistency
  family: CAMPflat
  metric: nis                 # the 3-D innovation's NIS, mean over runs
  rule: {between: [0.0, 3.0]}
- id: nees_six_fold
  quote: "NEES, by contrast, averages ?? against an expected 4 --- ??, the state covariance roughly six times smaller than the estimation error"
  file: main.tex
  line: 1531
  section: Filter Consistency
  family: CAMPflat
  metric: nees                # pooled NEES of the 4-D state; "six times smaller" read as NEES / 4 ~ 6
  rule: {approx: 24.0, rel: about}
- id: cross_range_cell
  quote: "The cross-range figure is about one 8.0 m range cell, at the measurement floor"
  file: main.tex
  line: 1723
  section: Detection and Tracking Performance (tracking accuracy)
  family: CAMPflat
  metric: dy_rmse_m
  rule: {approx: 8.0, rel: about}
- id: range_endfire_ratio
  quote: "the range error grows by 1.34x from broadside toward the low-beta transit ends"
  file: main.tex
  line: 1686
  section: Detection and Tracking Performance (error vs bistatic angle)
  family: CAMPflat
  metric: range_endfire_broadside_ratio
  rule: {approx: 1.34, rel: stated}
- id: azimuth_endfire_ratio
  quote: "and the azimuth error by 1.94x (correlations -0.51 and -0.24 over 368 target-matched CPIs)"
  file: main.tex
  line: 1688
  section: Detection and Tracking Performance (error vs bistatic angle)
  family: CAMPflat
  metric: azimuth_endfire_broadside_ratio
  rule: {approx: 1.94, rel: stated}
- id: range_beta_corr
  quote: "and the azimuth error by 1.94x (correlations -0.51 and -0.24 over 368 target-matched CPIs)"
  file: main.tex
  line: 1688
  section: Detection and Tracking Performance (error vs bistatic angle)
  family: CAMPflat
  metric: range_beta_corr     # correlation of |range error| with the bistatic angle
  rule: {approx: -0.51, rel: stated}
- id: azimuth_beta_corr
  quote: "and the azimuth error by 1.94x (correlations -0.51 and -0.24 over 368 target-matched CPIs)"
  file: main.tex
  line: 1688
  section: Detection and Tracking Performance (error vs bistatic angle)
  family: CAMPflat
  metric: azimuth_beta_corr
  rule: {approx: -0.24, rel: stated}

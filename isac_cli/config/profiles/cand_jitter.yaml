# Candidate profile "cand_jitter" (issue 23 part 2, mechanism selection by falsification): the
# testbed profile's -8 m timing bias and 2.3 m per-CPI spread with per-occasion timing jitter as the
# mechanism of the rank-1 echo-cell SNR signature (17 dB), calibrated on it:
#   isac calibrate jitter campaigns/detector_pd.yaml -c rcs_0_testbed   (before the falsification)
# This was the testbed profile until its predictions were measured against every signature
# (isac signatures --candidates): several contradict the text, so the testbed profile no longer
# carries it (testbed.yaml, timing_jitter_sigma_s). Not a profile to publish under.
description: >-
  Candidate: OAI gNB uplink timing reference: a constant -8 m excess-range bias, a per-CPI reference error
  (the 2.3 m residual spread) and per-occasion timing jitter (the rank-1 echo-cell SNR of 17 dB);
  no clock, oscillator or chain impairments (rfsimulator IQ loopback, calibrated ports).
parameters:
  timing_offset_s: 2.6685127615852163e-08
  timing_cpi_sigma_s: 7.581520350012781e-09
  timing_jitter_sigma_s: 8.131e-10
  sampling_clock_offset_ppm: 0.0
  phase_noise_sigma_deg: 0.0
  cfo_jitter_sigma_hz: 0.0
  rx_gain_sigma_db: 0.0
  rx_phase_sigma_deg: 0.0
  cpi_drop_probability: 0.0
  static_return_loss_db: 0.0
sources:
  timing_offset_s: >-
    quoted. Sec. Filter Consistency (main.tex l.1548-1550): "the bistatic range estimate carries a
    consistent bias of about -8 m -- roughly one range cell". The gNB measures excess delay from
    its uplink timing reference (Sec. Bistatic Geometry, l.482-484: the direct path "is used as
    the timing reference"); a reference late by tau reads every excess range c tau short, so
    tau = 8 m / c = 26.685 ns.
  timing_cpi_sigma_s: >-
    calibrated from one signature: the same sentence (l.1549-1550), "against a residual spread of
    only 2.3 m". Calibration: the spread of the excess-range error about its mean is the
    quadrature sum of the ideal receiver's floor -- bin rounding, 1.2199 m / sqrt(12) = 0.3521 m
    (README, measured) -- and the per-CPI reference error c sigma, held over the CPI (a range
    shift, not a smear): sigma = sqrt(2.3^2 - 0.3521^2) m / c = 7.5815 ns.
  timing_jitter_sigma_s: >-
    calibrated from one signature: App. Detector Characterization, "Why RCS and not measured
    echo-cell SNR" (l.2255-2257): "echo-cell SNR falls from 32 to 17 to 15 dB at deflation rank 0,
    1 and 2". Calibration: bisection in log sigma_j
    (isac_cli.channel.impairments.calibrate_jitter_sigma_s) until the median rank-1 echo-cell
    SNR (detector_pd's cell_snr_db: best on-target SNR among the 512 cells of largest raw margin)
    of the flat-LOS transit at the appendix's +0 dBsm operating point (campaigns/detector_pd.yaml,
    rcs_0), seeds 1001-1003, all 64 CPIs, with the two timing parameters above, is 17 dB. The
    rank-0 and rank-2 values are predictions (README, "Impairment profiles").
  sampling_clock_offset_ppm: >-
    off. The text states no clock offset or delay drift, and its radio link is OAI rfsimulator's
    baseband IQ loopback, which "has no physical RF stage" (Table simtarget, l.1381): one
    sample clock, no drift to derive.
  phase_noise_sigma_deg: >-
    off. No oscillator in the loop ("no physical RF stage", Table simtarget, l.1381); the text
    gives no phase-noise figure or signature.
  cfo_jitter_sigma_hz: >-
    off. The pipeline compensates an inter-occasion CFO phase ramp (Sec. Clutter-Subspace
    Deflation, l.1130-1131) but the text states neither its value nor any variation per occasion.
  rx_gain_sigma_db: >-
    off. The PHY works on "calibrated per-port channel estimates" (Sec. Discussion, l.1930-1931) and
    the array response comes from "the ray tracer's own per-element path solving" (Sec. AoA,
    l.1225-1226): no chain mismatch is described.
  rx_phase_sigma_deg: >-
    off. As rx_gain_sigma_db (l.1930-1931, l.1225-1226).
  cpi_drop_probability: >-
    off. The text reports whole-CPI detection dropouts but no rate (their figures are held-out
    macros, e.g. CAMPflatDetGapMax, CAMPpdOpPd) and names no mechanism (Sec. Future Work,
    l.2046-2049: "an upstream diagnosis of the CFO/deflation/CFAR-reference interaction"); a
    dropout must come from a mechanism above or not at all.
  static_return_loss_db: >-
    off. The direct path is "the sole strong static return in the flat-LOS single-target scene"
    (Table simtarget, clutter-deflation rank, l.1353) and arrives first as the timing reference
    (l.482-484); nothing in the text weakens it. (The candidate profile cand_capture tests the
    opposite, for the rank pattern.)

# Impairment profile "testbed": the receiver effects of the paper's OAI testbed, as mechanisms
# (isac_cli/channel/impairments.py; DESIGN.md "Impairment profiles"). A configuration selects it
# with `impairments: {profile: testbed}`; these parameters fill every impairments field the
# manifest does not state (explicit manifest values override them).
#
# Rule: every parameter is quoted from the paper's text (section and main.tex line given) or
# derived from ONE stated signature by ONE documented calibration. Nothing here is fitted to a
# tracking metric; everything downstream of the channel is a prediction. A mechanism with no
# signature in the text is off (0) and says why.
description: >-
  OAI gNB uplink timing reference: a constant -8 m excess-range bias and a per-CPI reference
  error (the 2.3 m residual spread); no clock, oscillator or chain impairments (rfsimulator IQ
  loopback, calibrated ports). The rank-1 echo-cell SNR of 17 dB has no surviving mechanism
  (per-occasion timing jitter, cand_jitter, is falsified).
parameters:
  timing_offset_s: 2.6685127615852163e-08
  timing_cpi_sigma_s: 7.581520350012781e-09
  timing_jitter_sigma_s: 0.0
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
    off: falsified. Per-occasion timing jitter was this profile's mechanism for the rank-1
    echo-cell SNR of 17 dB (App. Detector Characterization, l.2255-2257), calibrated on it
    (candidate profile cand_jitter, sigma_j = 0.8131 ns). Its other predictions contradict the
    text: a static-clutter residual puts several detections in every flat-LOS CPI (0 %
    single-detection CPIs against "a single physical target yields a single detection per
    CPI", l.1193), leaves no flat-LOS single-detection rate for the canyon's to collapse from
    (l.2433), raises the echo-cell SNR from 17 to 30 dB at rank 2 (against 15, l.2256) and
    makes the whole-CPI dropout rank-dependent (l.2047). `isac signatures --candidates`
    measures each. A mechanism falsified by a stated signature is not kept, so the rank-1
    signature is left without a mechanism here (README, "The testbed profile and its rivals").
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

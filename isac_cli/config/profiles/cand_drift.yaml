# Candidate profile "cand_drift" (issue 23 part 2, mechanism selection by falsification): the testbed
# profile with its per-occasion timing jitter replaced by ONE other candidate for the rank-1
# echo-cell SNR signature: sampling_clock_offset_ppm, calibrated like the jitter (bisection of the median rank-1
# echo-cell SNR of detector_pd's rcs_0 onto 17 dB, seeds 1001-1003, all 64 CPIs:
#   isac calibrate jitter campaigns/mechanisms_rank.yaml -c rcs_0_cand_drift --field sampling_clock_offset_ppm).
# Not a profile to publish under: it exists to have its predictions of every signature measured
# (isac signatures --candidates). The bias and the spread are the testbed profile's, quoted there.
description: >-
  Candidate: the testbed's -8 m timing bias and 2.3 m per-CPI spread, with sampling_clock_offset_ppm in place of the
  per-occasion timing jitter.
parameters:
  timing_offset_s: 2.6685127615852163e-08
  timing_cpi_sigma_s: 7.581520350012781e-09
  timing_jitter_sigma_s: 0.0
  sampling_clock_offset_ppm: 0.9403
  phase_noise_sigma_deg: 0.0
  cfo_jitter_sigma_hz: 0.0
  rx_gain_sigma_db: 0.0
  rx_phase_sigma_deg: 0.0
  cpi_drop_probability: 0.0
sources:
  sampling_clock_offset_ppm: >-
    calibrated from one signature, as the testbed profile's timing_jitter_sigma_s: the rank-1
    echo-cell SNR of 17 dB (App. Detector characterization, l.2255-2257). The bisection reaches
    it at 0.9403 ppm (17.00 dB; seeds 1001-1003, all 64 CPIs). Not a claim that the testbed has
    a clock offset: rfsimulator has one sample clock (testbed.yaml's own source for 0 ppm).

# Candidate profile "cand_capture" (issue 23 part 2, mechanism selection by falsification): the text's
# own lead for the rank pattern, an echo-contaminated deflation subspace. App. Detector
# characterization (main.tex l.2251-2253): "The rank-one clutter-subspace deflation ... is
# data-adaptive, so it captures a growing share of the target as the echo strengthens". The
# dominant left singular vector u_1 of H takes a share of the echo's slow-time vector only when the
# echo's singular value approaches the static return's (the share is ~ (rho s_echo / s_static)^2,
# rho the tone correlation of the two responses); in the modelled flat-LOS scene the static return
# is ~50 dB above the echo (s_2 / s_1 = -49.7 dB measured, 0 dBsm, CPI 10), so the ideal receiver
# captures nothing. The one parameter that lets u_1 capture the echo is the static return's level
# relative to the echo: static_return_loss_db attenuates the direct and ground taps in the estimate.
# Calibrated like the jitter (bisection of the median rank-1 echo-cell SNR of detector_pd's rcs_0
# onto 17 dB, seeds 1001-1003, all 64 CPIs:
#   isac calibrate jitter campaigns/mechanisms_rank.yaml -c rcs_0_cand_capture --field static_return_loss_db).
# Not a profile to publish under: it exists to have its predictions of every signature measured
# (isac signatures --candidates). The bias and the spread are the testbed profile's, quoted there.
description: >-
  Candidate: the testbed's -8 m timing bias and 2.3 m per-CPI spread, with the static return
  attenuated until the rank-1 deflation vector captures the echo (static_return_loss_db) in place of
  the per-occasion timing jitter.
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
  static_return_loss_db: 50.73
sources:
  static_return_loss_db: >-
    calibrated from one signature, as the testbed profile's timing_jitter_sigma_s: the rank-1
    echo-cell SNR of 17 dB (App. Detector characterization, l.2255-2257): bisection in
    log(loss) over [1, 80] dB; 50.73 dB gives a median rank-1 echo-cell SNR of 17.03 dB (seeds
    1001-1003, all 64 CPIs). Against the text: the direct path is "the sole strong static
    return" (l.1353); at this loss it is about as strong as the echo (s_2/s_1 ~ 0 dB, not -50).

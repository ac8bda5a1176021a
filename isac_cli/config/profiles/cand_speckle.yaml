# Candidate profile "cand_speckle" (issue 23 part 2, mechanism selection by falsification): the testbed
# profile plus ONE candidate for the rank-1 echo-cell SNR signature: echo speckle, a share of the
# echo's power redrawn per SRS occasion and element (isac_cli/channel/impairments.py), calibrated
# like the others (bisection of the median rank-1 echo-cell SNR of detector_pd's rcs_0 onto 17 dB,
# seeds 1001-1003, all 64 CPIs:
#   isac calibrate jitter campaigns/mechanisms_rank.yaml -c rcs_0_cand_speckle --field echo_diffuse_fraction).
# Not a profile to publish under: it exists to have its predictions of every signature measured.
description: >-
  Candidate: the testbed's -8 m timing bias and 2.3 m per-CPI spread, plus per-occasion echo speckle
  (the paper's diffuse-sphere target, ray-traced per step).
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
  echo_diffuse_fraction: 1.0
sources:
  echo_diffuse_fraction: >-
    calibrated from one signature, as the other candidates: the rank-1 echo-cell SNR of 17 dB
    (App. Detector characterization, l.2255-2257). The mechanism's basis: the UAV "is modeled as a
    diffuse sphere (radius 3 m, scattering coefficient 0.9)" (Sec. Scenario, l.1421-1422), with
    "ray-traced echo coefficients (bistatic delay, Doppler shift, complex amplitude) for the UAV
    at every simulation step" (l.1434-1436); Sionna RT's diffuse-sphere echo is speckle that jumps
    +-10 dB and in phase between solves 2 cm apart (shared/notes/sionna-rt.md), one SRS period of
    the 2 m/s transit. Independent per element pair: each is solved on its own
    (synthetic_array=False). The bisection ends at the bracket's top: f = 1 (fully developed speckle,
    no coherent share) gives 17.05 dB (seeds 1001-1003, all 64 CPIs), within the bisection's
    0.05 dB tolerance, so the candidate is the parameter-free limit.

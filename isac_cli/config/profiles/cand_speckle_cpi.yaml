# Candidate profile "cand_speckle_cpi" (issue 23 part 2, mechanism selection by falsification): the
# testbed profile plus ONE candidate for the bearing signatures (the heavy-tailed azimuth error, its
# level a little below the 9 deg prior, its growth toward endfire): echo speckle drawn once per CPI
# and receive element and held over the CPI's occasions (isac_cli/channel/impairments.py), so the
# echo stays a coherent slow-time tone (Doppler and echo-cell SNR kept) while the array sees a
# different diffuse sum per element. Calibrated on the stated azimuth-error correlation with the
# bistatic angle:
#   isac calibrate bearing campaigns/mechanisms_bearing.yaml -c speckle_cpi
# Not a profile to publish under: it exists to have its predictions of every signature measured.
description: >-
  Candidate: the testbed's -8 m timing bias and 2.3 m per-CPI spread, plus echo speckle per receive
  element held over each CPI (the diffuse-sphere echo re-solved once per CPI, element by element).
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
  echo_diffuse_fraction: 0.04614
  echo_speckle_period: cpi
sources:
  echo_speckle_period: >-
    the mechanism. The UAV "is modeled as a diffuse sphere (radius 3 m, scattering coefficient 0.9)"
    (Sec. Scenario, l.1421-1422), its echo coefficients ray-traced "at every simulation step"
    (l.1434-1436), the element geometry "encoded by the ray tracer's own per-element path solving"
    (Sec. AoA, l.1225-1226): each element's echo is its own Monte-Carlo sum of diffuse rays. Held over
    the CPI, not redrawn per occasion (cand_speckle): the text's echo keeps its Doppler (range rate,
    sign reversal) and its rank-0 echo-cell SNR of 32 dB, which a per-occasion redraw spreads over
    every Doppler bin; a per-element solve costs 0.33-0.40 s on a CPU (shared/notes/sionna-rt.md),
    so a real-time step is not shorter than a CPI.
  echo_diffuse_fraction: >-
    calibrated from one signature: the correlation of the azimuth error with the bistatic angle,
    "-0.24 over 368 target-matched CPIs" (Sec. Detection and Tracking Performance, l.1688), pooled
    over the five flat-LOS seeds (isac calibrate bearing: bisection in log f over [1e-3, 1]; the
    correlation rises from the ideal receiver's -0.90, the cone-angle bias growing toward endfire,
    toward 0 as geometry-independent scatter grows). f = 0.04614 gives -0.237 over 320 CPIs.

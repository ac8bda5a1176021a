# The flat-LOS transit in the street canyon: same geometry, pipeline and seeds; only the
# buildings differ (paper Appendix Street-Canyon), so the comparison is paired by seed.
extends: flat_los.yaml
campaign: nlos
description: The flat-LOS transit in the six-building street canyon (paper Appendix Street-Canyon).
scene: ../scenes/street_canyon.yaml
configurations:
  baseline: {}
  testbed: {impairments: {profile: testbed}}   # the testbed impairment profile (isac_cli/config/profiles/)
  testbed_jitter: {impairments: {profile: cand_jitter, timing_offset_s: 0.0, timing_cpi_sigma_s: 0.0}}

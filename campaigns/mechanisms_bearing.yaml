# The calibration manifest of the bearing candidate (issue 23 part 2): the flat_los baseline transit
# under the testbed profile with per-CPI echo speckle, for
#   isac calibrate bearing campaigns/mechanisms_bearing.yaml -c speckle_cpi
# (isac_cli/config/profiles/cand_speckle_cpi.yaml quotes the result). Not part of `make all`.
extends: flat_los.yaml
campaign: mechanisms_bearing
description: The flat_los baseline transit under the testbed profile plus per-CPI echo speckle (the bearing candidate's calibration).
configurations:
  speckle_cpi: {impairments: {profile: testbed, echo_diffuse_fraction: 0.05, echo_speckle_period: cpi}}

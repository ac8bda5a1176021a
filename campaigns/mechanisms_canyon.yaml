# Mechanism selection by falsification (issue 23 part 2): the nlos baseline transit under the ideal
# receiver, the testbed profile and each candidate mechanism profile
# (isac_cli/config/profiles/cand_*.yaml), for the signature rows that read CAMPnlos
# (isac_cli/families/testbed/signatures.yaml); `isac signatures --candidates` scores them, with
# mechanisms_rank.yaml for the deflation-rank rows. `make mechanisms` runs all three.
extends: nlos.yaml
campaign: mechanisms_canyon
description: The nlos baseline transit under the ideal receiver, the testbed profile and each candidate mechanism.
profile_twins: [testbed, cand_jitter, cand_phase, cand_cfo, cand_drift, cand_capture, cand_speckle, cand_speckle_cpi]
configurations:
  baseline: {}

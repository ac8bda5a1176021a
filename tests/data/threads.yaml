# One flat-LOS testbed run, 4 CPIs: the full-size sensing arrays (4 ports x 64 occasions x 624
# tones, 4096-point range axis) whose matrix products a threaded BLAS could split differently.
extends: ../../campaigns/flat_los.yaml
campaign: threads
seeds: [1001]
num_cpi: 4
configurations:
  testbed: {impairments: {profile: testbed}}

# Many UAVs in the flat scene (issue 21): 1, 2, 4 and 8 simultaneous targets, the paper's
# tracker (gated Hungarian, now with more than one row to assign) beside the JPDA tracker, ideal
# and testbed profiles. The first k targets of one fixed set of eight form the k-UAV scene.
extends: flat_los.yaml
campaign: multi_uav
description: >-
  1 / 2 / 4 / 8 UAVs (altitudes 50.3-61.9 m, 1.65-2.07 m/s, straight paths in many headings),
  flat LOS, 10 seeds; GNN and JPDA; ideal and testbed profiles.
seeds: [1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010]
notes:
  targets: >-
    uav1 is the paper's transit; uav2-uav8 are 41 s straight paths from a seeded search
    (isac_cli/families/multi_uav/design.py; it reads no metric). In the 2- and 4-UAV scenes no
    pair of targets ever shares an NMS cell (below): they are separated by more than a
    resolution cell in excess range or range rate at every CPI. The 85 m gate is too crowded for
    eight such paths: in the 8-UAV scene the worst pair shares a cell in 22 % of the CPIs.
    Ground tracks cross (uav1 with uav2 and uav8, uav4 with uav2, uav5, uav7 and uav8, uav7 with
    uav3 and uav8), uav5 and uav6 run side by side along the south edge; altitudes differ by up
    to 11.6 m.
  nms: >-
    With several echoes the single-peak NMS of the paper (18 range bins, every Doppler bin)
    keeps one detection per 22 m of excess range, and without a range window the range sinc's
    -13 dB sidelobes survive a smaller neighbourhood (4.5 detections per CPI for one UAV with a
    7-bin one). Here the range profile is Hann-windowed (-31 dB sidelobes, below the 20 dB
    keep-strongest window) and the NMS neighbourhood is one main lobe of the windowed waveform:
    2 c/B = 16 m = 13 range bins, and 2 Doppler cells = 4 bins of the 2x zero-padded DFT. Two
    targets inside one such cell are one peak: the resolution limit, not a tracker failure.
  image_band: >-
    Rank-1 deflation removes each return's projection on the (constant) clutter vector, i.e. its
    CPI mean, so a slow UAV leaves a replica of itself at zero Doppler, at its own range and
    bearing, about -18 dB at 2.5 native Doppler bins out (the rectangular Dirichlet kernel), and a
    UAV crossing zero Doppler is split into two lobes either side of the notch. Under the 4-bin
    Doppler NMS each replica or second lobe is a detection, and under 1-of-1 initiation a track:
    in the ideal flat scene every spurious track life of the paper's tracker starts from a
    detection within 0.21 m/s of zero Doppler (n1: a second life in every seed, IDF1 0.883).
    nms_image_band makes a kept peak also suppress the cells of its range neighbourhood inside
    the Hann window's main lobe around zero Doppler (+-4 bins) and inside its half-power beam, for
    peaks close enough to zero Doppler for their image to clear the 20 dB keep window
    (isac_cli/phy/nms.py): inside the notch targets are resolved in range and by the array's
    beam, not in Doppler. The *_noimage configurations keep the plain 4-bin NMS for comparison.
  tracker: >-
    The paper's tracker with unique identities (a three-slot pool cannot name eight tracks; a
    reused slot would count as an identity switch); JPDA with its default P_D = 0.9 and
    jpda.initiation: map (detections its most probable joint event leaves unassigned start
    tracks; under the default absorb a second UAV inside a track's gate never gets one). The 2-D EKF
    keeps the paper's 55 m height prior while the targets fly at 50.3-61.9 m, as a fielded
    single-prior tracker would.
targets:   # the eight-UAV scene; n1 / n2 / n4 take the first 1 / 2 / 4
  - &uav1
    name: uav1
    trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
  - &uav2
    name: uav2
    trajectory: {kind: transit, start_m: [-29.2, -16.5, 56.8], end_m: [52.6, -38.7, 56.8], speed_mps: 2.067}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
  - &uav3
    name: uav3
    trajectory: {kind: transit, start_m: [27.7, 44.6, 61.9], end_m: [-40.4, 51.1, 61.9], speed_mps: 1.668}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
  - &uav4
    name: uav4
    trajectory: {kind: transit, start_m: [18.3, -48.7, 58.9], end_m: [-12.2, 24.7, 58.9], speed_mps: 1.938}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
  - &uav5
    name: uav5
    trajectory: {kind: transit, start_m: [42.7, -41.2, 59.3], end_m: [-30.1, -39.5, 59.3], speed_mps: 1.776}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
  - &uav6
    name: uav6
    trajectory: {kind: transit, start_m: [-38.8, -39.4, 59.6], end_m: [27.5, -52.6, 59.6], speed_mps: 1.648}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
  - &uav7
    name: uav7
    trajectory: {kind: transit, start_m: [-32.5, -19.4, 50.3], end_m: [11.3, 50.9, 50.3], speed_mps: 2.02}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
  - &uav8
    name: uav8
    trajectory: {kind: transit, start_m: [-27.7, 11.3, 50.7], end_m: [39.8, 0.4, 50.7], speed_mps: 1.667}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
num_cpi: 64
sensing: {range_window: hann, nms_range_radius_bins: 13, nms_doppler_radius_bins: 4, nms_image_band: true, rd_snapshot_cpis: []}
tracker: {id_policy: unique}
metrics:
  families: [tracking, multi_target]
configurations:
  # the paper's tracker (gated Hungarian)
  n1: {targets: [*uav1]}
  n2: {targets: [*uav1, *uav2]}
  n4: {targets: [*uav1, *uav2, *uav3, *uav4]}
  n8: {}
  # JPDA/PDA on the same detections (tracker-only twins share the cached sensing stage)
  n1_jpda: {targets: [*uav1], tracker: {associator: jpda, jpda: {initiation: map}}}
  n2_jpda: {targets: [*uav1, *uav2], tracker: {associator: jpda, jpda: {initiation: map}}}
  n4_jpda: {targets: [*uav1, *uav2, *uav3, *uav4], tracker: {associator: jpda, jpda: {initiation: map}}}
  n8_jpda: {tracker: {associator: jpda, jpda: {initiation: map}}}
  # the same under the testbed impairment profile (render-tex --profile testbed reads these twins)
  n1_testbed: {targets: [*uav1], impairments: {profile: testbed}}
  n2_testbed: {targets: [*uav1, *uav2], impairments: {profile: testbed}}
  n4_testbed: {targets: [*uav1, *uav2, *uav3, *uav4], impairments: {profile: testbed}}
  n8_testbed: {impairments: {profile: testbed}}
  n1_jpda_testbed: {targets: [*uav1], tracker: {associator: jpda, jpda: {initiation: map}}, impairments: {profile: testbed}}
  n2_jpda_testbed: {targets: [*uav1, *uav2], tracker: {associator: jpda, jpda: {initiation: map}}, impairments: {profile: testbed}}
  n4_jpda_testbed: {targets: [*uav1, *uav2, *uav3, *uav4], tracker: {associator: jpda, jpda: {initiation: map}}, impairments: {profile: testbed}}
  n8_jpda_testbed: {tracker: {associator: jpda, jpda: {initiation: map}}, impairments: {profile: testbed}}
  # the receiver without the image band (the plain 4-bin Doppler NMS), for comparison
  n1_noimage: {targets: [*uav1], sensing: {nms_image_band: false}}
  n4_noimage: {targets: [*uav1, *uav2, *uav3, *uav4], sensing: {nms_image_band: false}}
  n8_noimage: {sensing: {nms_image_band: false}}
  # uav2-uav4 each flown alone (uav1 alone is n1): the per-target GOSPA of the 4-UAV scene
  # beside the same targets without the others separates crowding from each path's geometry
  solo2: {targets: [*uav2]}
  solo3: {targets: [*uav3]}
  solo4: {targets: [*uav4]}
  solo2_testbed: {targets: [*uav2], impairments: {profile: testbed}}
  solo3_testbed: {targets: [*uav3], impairments: {profile: testbed}}
  solo4_testbed: {targets: [*uav4], impairments: {profile: testbed}}
  # the ground tracks above at the tracker's 55 m height prior: association and identity without
  # the prior's height mismatch (which alone puts uav3, 6.9 m above it, ~20 m off in x)
  n2_h55:
    targets: [*uav1, &uav2_h55 {name: uav2, trajectory: {kind: transit, start_m: [-29.2, -16.5, 55.0], end_m: [52.6, -38.7, 55.0], speed_mps: 2.067}, rcs: {kind: explicit, rcs_dbsm: 13.9}}]
  n4_h55:
    targets:
      - *uav1
      - *uav2_h55
      - &uav3_h55 {name: uav3, trajectory: {kind: transit, start_m: [27.7, 44.6, 55.0], end_m: [-40.4, 51.1, 55.0], speed_mps: 1.668}, rcs: {kind: explicit, rcs_dbsm: 13.9}}
      - &uav4_h55 {name: uav4, trajectory: {kind: transit, start_m: [18.3, -48.7, 55.0], end_m: [-12.2, 24.7, 55.0], speed_mps: 1.938}, rcs: {kind: explicit, rcs_dbsm: 13.9}}
  n8_h55:
    targets:
      - *uav1
      - *uav2_h55
      - *uav3_h55
      - *uav4_h55
      - &uav5_h55 {name: uav5, trajectory: {kind: transit, start_m: [42.7, -41.2, 55.0], end_m: [-30.1, -39.5, 55.0], speed_mps: 1.776}, rcs: {kind: explicit, rcs_dbsm: 13.9}}
      - &uav6_h55 {name: uav6, trajectory: {kind: transit, start_m: [-38.8, -39.4, 55.0], end_m: [27.5, -52.6, 55.0], speed_mps: 1.648}, rcs: {kind: explicit, rcs_dbsm: 13.9}}
      - &uav7_h55 {name: uav7, trajectory: {kind: transit, start_m: [-32.5, -19.4, 55.0], end_m: [11.3, 50.9, 55.0], speed_mps: 2.02}, rcs: {kind: explicit, rcs_dbsm: 13.9}}
      - &uav8_h55 {name: uav8, trajectory: {kind: transit, start_m: [-27.7, 11.3, 55.0], end_m: [39.8, 0.4, 55.0], speed_mps: 1.667}, rcs: {kind: explicit, rcs_dbsm: 13.9}}
  n2_h55_jpda: {targets: [*uav1, *uav2_h55], tracker: {associator: jpda, jpda: {initiation: map}}}
  n4_h55_jpda: {targets: [*uav1, *uav2_h55, *uav3_h55, *uav4_h55], tracker: {associator: jpda, jpda: {initiation: map}}}
  n8_h55_jpda: {targets: [*uav1, *uav2_h55, *uav3_h55, *uav4_h55, *uav5_h55, *uav6_h55, *uav7_h55, *uav8_h55], tracker: {associator: jpda, jpda: {initiation: map}}}

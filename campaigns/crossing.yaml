# Two UAVs crossing in azimuth at equal bistatic range (issue 21): identity at the crossing.
extends: multi_uav.yaml
campaign: crossing
description: >-
  The paper's transit (northbound, 55 m) and an eastbound UAV at 58 m crossing its ground track
  at (27, 1) m 20.8 s in, when their azimuths cross and their excess ranges agree to 4.2 m; GNN
  and JPDA, ideal and testbed; and a mirror pair no range-Doppler cell separates. 10 seeds.
notes:
  geometry: >-
    north: x = 27 m, y -40 -> 42 m at 2 m/s (the paper's transit). east: y = 1 m, x -14 -> 68 m
    at 2 m/s, 3 m higher. At the azimuth crossing (t = 20.8 s) the excess ranges differ by
    4.2 m (a quarter of the 16 m NMS cell) and the range rates by 0.86 m/s (three 0.28 m/s
    cells): the Doppler separates them at every CPI (design.py's unresolved_fraction is 0).
  mirror: >-
    The mirror configuration flies the second UAV southbound on the same line at 58 m: with the
    gNB and the UE on the x axis the pair is nearly mirror-symmetric about the baseline (y = 1 m
    and 3 m of altitude apart), so their excess ranges agree to 5.2 m and their range rates to
    0.12 m/s at every CPI, inside one 16 m x 0.28 m/s NMS cell: one range-Doppler peak, one
    detection per CPI for two UAVs. No stage of this gNB separates them (azimuth is
    estimated per detection); the configuration measures what the tracker makes of it.
targets:
  - name: north
    trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
  - name: east
    trajectory: {kind: transit, start_m: [-14.0, 1.0, 58.0], end_m: [68.0, 1.0, 58.0], speed_mps: 2.0}
    rcs: {kind: explicit, rcs_dbsm: 13.9}
configurations:
  gnn: {}
  jpda: {tracker: {associator: jpda, jpda: {initiation: map}}}
  gnn_testbed: {impairments: {profile: testbed}}
  jpda_testbed: {tracker: {associator: jpda, jpda: {initiation: map}}, impairments: {profile: testbed}}
  mirror:
    targets:
      - name: north
        trajectory: {kind: transit, start_m: [27.0, -40.0, 55.0], end_m: [27.0, 42.0, 55.0], speed_mps: 2.0}
        rcs: {kind: explicit, rcs_dbsm: 13.9}
      - name: south
        trajectory: {kind: transit, start_m: [27.0, 42.0, 58.0], end_m: [27.0, -40.0, 58.0], speed_mps: 2.0}
        rcs: {kind: explicit, rcs_dbsm: 13.9}

# Placement and range-gate sweep (beyond the paper: the "transmitter-placement / range-gate
# sweep" its Appendix "Multistatic geometry" names as the next consolidation). UE2 on a 4 x 3 grid
# over the scene, each cell with the range gate its UE2 needs; the 4-element ULA (UE2's range
# diversity alone) and the 2x4 UPA (the hybrid); 10 seeds per cell, full live pipeline.
# `make sweep` (excluded from `make all`: it takes longer than 5 minutes).
extends: multistatic.yaml
campaign: placement_sweep
description: >-
  UE2 at x in {-60, -20, 20, 60} m, y in {-50, 0, 50} m (z 1.5 m); per cell the gate
  ceil((max excess range + 5 m) / 10 m) * 10 m, at least the canonical 85 m; ULA and UPA; 10 seeds.
seeds: [1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010]
notes:
  gate: >-
    Each cell's gate is ceil((max over the transit of UE2's excess range + 5 m) / 10 m) x 10 m,
    at least 85 m: the smallest round gate that admits UE2's echo on the whole transit with a
    5 m margin (the configuration comment gives the excess-range span). tests/test_multistatic.py
    recomputes it from the geometry.
  report: >-
    The strongest detection of each pair and CPI only (sensing.max_detections: 1, as
    multistatic's *_strongest rows): the sweep isolates the placement. With the full report the
    noise peaks admitted at alpha = 1 dominate the ULA's poorly conditioned height
    (multistatic ula_2ue vs ula_2ue_strongest).
  grid: >-
    (60, 0) sits 5 m from UE1 (nearly the same pair) and (20, 0) on the gNB-UE1 baseline: the
    colinear worst cases; (-60, 0) is next to the strong-GDOP placement of campaigns/multistatic.yaml.
sensing:
  max_detections: 1
metrics:
  families: [altitude]
configurations:
  ula_x-60_y-50:   # UE2 excess range 167-204 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [&ue1 {name: ue1, position_m: [55.0, 0.0, 1.5], comb_offset: 0, cyclic_shift: 0}, {name: ue2, position_m: [-60.0, -50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 210.0]}
  ula_x-60_y0:   # UE2 excess range 196-212 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-60.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 220.0]}
  ula_x-60_y50:   # UE2 excess range 167-202 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-60.0, 50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 210.0]}
  ula_x-20_y-50:   # UE2 excess range 115-161 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-20.0, -50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 170.0]}
  ula_x-20_y0:   # UE2 excess range 127-146 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-20.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 160.0]}
  ula_x-20_y50:   # UE2 excess range 115-158 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-20.0, 50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 170.0]}
  ula_x20_y-50:   # UE2 excess range 65-118 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [20.0, -50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 130.0]}
  ula_x20_y0:   # UE2 excess range 70-92 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [20.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 100.0]}
  ula_x20_y50:   # UE2 excess range 65-116 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [20.0, 50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 130.0]}
  ula_x60_y-50:   # UE2 excess range 37-86 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [60.0, -50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 100.0]}
  ula_x60_y0:   # UE2 excess range 39-59 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [60.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 85.0]}
  ula_x60_y50:   # UE2 excess range 37-84 m
    gnb: {array: {kind: ula, num_rows: 1, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [60.0, 50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 90.0]}
  upa_x-60_y-50:   # UE2 excess range 167-204 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-60.0, -50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 210.0]}
  upa_x-60_y0:   # UE2 excess range 196-212 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-60.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 220.0]}
  upa_x-60_y50:   # UE2 excess range 167-202 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-60.0, 50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 210.0]}
  upa_x-20_y-50:   # UE2 excess range 115-161 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-20.0, -50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 170.0]}
  upa_x-20_y0:   # UE2 excess range 127-146 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-20.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 160.0]}
  upa_x-20_y50:   # UE2 excess range 115-158 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [-20.0, 50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 170.0]}
  upa_x20_y-50:   # UE2 excess range 65-118 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [20.0, -50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 130.0]}
  upa_x20_y0:   # UE2 excess range 70-92 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [20.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 100.0]}
  upa_x20_y50:   # UE2 excess range 65-116 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [20.0, 50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 130.0]}
  upa_x60_y-50:   # UE2 excess range 37-86 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [60.0, -50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 100.0]}
  upa_x60_y0:   # UE2 excess range 39-59 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [60.0, 0.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 85.0]}
  upa_x60_y50:   # UE2 excess range 37-84 m
    gnb: {array: {kind: upa, num_rows: 2, num_cols: 4, spacing_wavelengths: 0.5}}
    ues: [*ue1, {name: ue2, position_m: [60.0, 50.0, 1.5], comb_offset: 1, cyclic_shift: 4}]
    sensing: {range_gate_m: [0.0, 90.0]}

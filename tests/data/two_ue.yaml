# Two bistatic pairs sharing the gNB (distinct combs): every table and metric carries both.
extends: smoke.yaml
campaign: two_ue
ues:
  - {name: ue1, position_m: [55.0, 0.0, 1.5], comb_offset: 0}
  - {name: ue2, position_m: [-20.0, 60.0, 1.5], comb_offset: 1, cyclic_shift: 4}
num_cpi: 4
sensing: {range_gate_m: [0.0, 200.0]}

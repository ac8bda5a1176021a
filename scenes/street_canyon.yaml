# Street canyon: six box buildings whose footprints and heights match Sionna RT's bundled
# simple_street_canyon scene (the paper's NLOS scene). Materials: ITU-R P.2040.
# The floor is dry ground, as in the paper (Sionna's bundled scene has concrete there).
name: street_canyon
description: Six buildings (21.8-50.9 m) lining the gNB-UE street; the gNB at 10 m looks up past them.
boundary_x_m: [-100, 100]
boundary_y_m: [-60, 60]
ground: {material: very_dry_ground, z_m: 0.0}
buildings:
  - {name: b1, x_m: [-62.1, -31.0], y_m: [-36.5, -8.6], height_m: 21.8, material: glass}
  - {name: b2, x_m: [32.4, 63.5], y_m: [10.3, 38.2], height_m: 21.8, material: brick}
  - {name: b3, x_m: [-62.4, -31.3], y_m: [9.6, 37.5], height_m: 29.1, material: marble}
  - {name: b4, x_m: [-15.1, 16.0], y_m: [9.6, 37.5], height_m: 50.9, material: marble}
  - {name: b5, x_m: [31.5, 62.6], y_m: [-36.5, -8.6], height_m: 29.1, material: glass}
  - {name: b6, x_m: [-15.1, 16.0], y_m: [-36.5, -8.6], height_m: 50.9, material: wood}

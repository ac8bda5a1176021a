# Flat line-of-sight benchmark: the street canyon with every building removed.
# Floor: low-permittivity dry ground (ITU-R P.2040 very_dry_ground, eps_r = 3).
name: flat_los
description: Ground plane only; unobstructed line of sight for the whole transit.
boundary_x_m: [-100, 100]
boundary_y_m: [-60, 60]
ground: {material: very_dry_ground, z_m: 0.0}
buildings: []

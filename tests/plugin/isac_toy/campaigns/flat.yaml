# The flat dry-ground scene (a copy: the family ships what its campaign needs).
name: flat_los
boundary_x_m: [-100, 100]
boundary_y_m: [-60, 60]
ground: {material: very_dry_ground, z_m: 0.0}
buildings: []

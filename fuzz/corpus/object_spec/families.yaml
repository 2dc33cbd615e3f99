# Parametric families for new categories; each [lo, hi] is drawn per --seed (and per instance).
- name: box
  family: box
  category: box
  count: 3
  mass_kg: [0.1, 0.5]
  parameters: {size_x_m: [0.03, 0.07], size_y_m: [0.07, 0.16], size_z_m: [0.07, 0.22], edge_radius_m: [0.001, 0.004]}
- name: can
  family: cylinder
  category: can
  count: 3
  mass_kg: [0.15, 0.45]
  parameters: {radius_m: [0.025, 0.04], height_m: [0.07, 0.16], edge_radius_m: 0.002}
- name: mug
  family: mug
  category: mug
  count: 3
  mass_kg: [0.25, 0.4]
  parameters: {outer_radius_m: [0.040, 0.048], height_m: [0.085, 0.11], wall_m: [0.004, 0.006],
               handle_radius_m: [0.026, 0.032], handle_offset_m: [0.006, 0.012]}
- name: shoe
  family: shoe
  category: shoe
  count: 3
  mass_kg: [0.25, 0.45]
  parameters: {length_m: [0.23, 0.29], width_m: [0.085, 0.105], heel_height_m: [0.10, 0.13],
               toe_height_m: [0.055, 0.07], mouth_width_m: [0.05, 0.058], mouth_length_m: [0.08, 0.11]}

# Twelve procedural mugs of varied size and handle placement (the handle anywhere about the axis), for
# the mug category (configs/categories/mug.yaml: the rim opposite the handle). Each parameter is drawn
# uniformly in its range per mug (lib/objects), so the family is the same for a given seed.
- name: mug
  family: mug
  category: mug
  count: 12
  mass_kg: [0.25, 0.4]
  parameters:
    outer_radius_m: [0.036, 0.046]
    height_m: [0.085, 0.115]
    wall_m: [0.004, 0.006]
    handle_radius_m: [0.026, 0.034]
    handle_offset_m: [0.008, 0.014]
    handle_azimuth_deg: [0, 360]

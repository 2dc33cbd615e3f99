# A hundred procedural boxes (lib/objects' box family), sized across the YCB boxes' range (x thinnest,
# y, z height as it stands), for issue 15's benchmark: a 100-object dataset end to end on 2 cores
# (`graspforge bench dataset`, docs/testing.md). Each parameter is drawn uniformly in its range per box,
# so the set is the same for a given seed.
- name: box
  family: box
  category: box
  count: 100
  mass_kg: [0.1, 0.5]
  parameters:
    size_x_m: [0.035, 0.065]
    size_y_m: [0.08, 0.16]
    size_z_m: [0.09, 0.21]

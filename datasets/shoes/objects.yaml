# Twenty-five procedural shoes of varied length, width and height, as the paper's physical shoe dataset
# (25 shoes, one held out), for the shoe category (configs/categories/shoe.yaml: on the collar, left of
# the mouth). Each parameter is drawn uniformly in its range per shoe (lib/objects). Parameters not
# listed keep ShoeParams' defaults (lib/objects/objects.h), among them collar_m: 0.035, the padded collar
# 35 mm deep round the mouth that the collar grasps close on (0 gives a bare 6 mm upper, as before).
- name: shoe
  family: shoe
  category: shoe
  count: 25
  mass_kg: [0.25, 0.45]
  parameters:
    length_m: [0.23, 0.29]
    width_m: [0.088, 0.104]
    heel_height_m: [0.105, 0.13]
    toe_height_m: [0.058, 0.07]
    mouth_length_m: [0.085, 0.11]
    mouth_width_m: [0.052, 0.062]

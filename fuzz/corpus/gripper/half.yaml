# Robotiq 2F-85 parallel-jaw gripper (datasheet: 0-85 mm stroke, 20-235 N grip force; the chassis is
# about 149 mm wide and 163 mm tall from the palm's back to the fingertips). Tool frame as in
# docs/formats.md: origin midway between the pads, +z approach, +y closing.
name: robotiq_2f85
stroke_min_m: 0.0
stroke_max_m: 0.085
force_min_n: 20
force_max_n: 235
force_default_n: 60
friction: 1.0
pad_width_m: 0.022
pad_length_m: 0.0375
pad_thickness
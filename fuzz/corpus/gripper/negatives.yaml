# Robotiq 2F-85 parallel-jaw gripper (datasheet: 0-85 mm stroke, 20-235 N grip force; the chassis is
# about 149 mm wide and 163 mm tall from the palm's back to the fingertips). Tool frame as in
# docs/formats.md: origin midway between the pads, +z approach, +y closing.
name: robotiq_2f85
stroke_min_m: -0.0
stroke_max_m: -0.085
force_min_n: 20
force_max_n: 235
force_default_n: 60
friction: -1.0
pad_width_m: -0.022
pad_length_m: -0.0375
pad_thickness_m: -0.008
finger_length_m: -0.045
finger_thickness_m: -0.012
palm_size_m: [0.07, 0.149, 0.09]
collision_margin_m: -0.001
# The grasp point (the point between the pads that should lie on the object's surface): on the axis,
# 0.75 mm inside the pads' palm-side end, so that a grasp with it on the surface has the pads' whole
# 37.5 mm length over the object. Snapping refinements move it onto the cloud.
grasp_point_m: [0.0, 0.0, -0.018]
visual_mesh: ""

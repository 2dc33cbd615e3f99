# Franka Emika Panda hand (Franka Hand), the gripper of ACRONYM and Contact-GraspNet. Tool frame as in
# docs/formats.md: origin midway between the pads, +z approach, +y closing. The hand's own frame
# (panda_hand, and ACRONYM's gripper frame) closes along x, not y: docs/formats.md gives the transform.
# Sources:
#  - Franka Hand datasheet (Franka Emika, "Panda" product manual): 80 mm stroke (40 mm per finger),
#    grip force 70 N continuous, 140 N maximum.
#  - ACRONYM's gripper collision mesh, data/franka_gripper_collision_mesh.stl in github.com/NVlabs/acronym
#    (commit d02f58f), measured: hand body x -0.1004..0.1040, y -0.0316..0.0316, z -0.0259..0.0660;
#    each finger 21 mm wide (y +-0.0105), from z = 0.0585 to the tip at z = 0.1122, its inner face at
#    x = +-0.0399 and outer face at x = +-0.0664 fully open. ACRONYM's own grasp marker draws the fingers
#    at x = +-0.041 from z = 0.066 to z = 0.1122 (acronym_tools/acronym.py, create_gripper_marker).
#  - franka_description (franka_ros): the hand's TCP at z = 0.1034 (tcp_xyz), the point between the
#    fingertips; Contact-GraspNet's grasp depth. The fingertip's rubber pad is about 18.5 mm long
#    (franka_description's fine finger collision box), so it spans z = 0.0942 .. 0.1127 around the TCP.
name: franka_panda
stroke_min_m: 0.0
stroke_max_m: 0.08
# No minimum is published (libfranka accepts any grasp force); 20 N as the Robotiq's, so the same force
# sweeps run on both.
force_min_n: 20
force_max_n: 140
force_default_n: 70
friction: 1.0
pad_width_m: 0.021
pad_length_m: 0.0185
# The finger's full depth at the pad is 26.5 mm (0.0399 .. 0.0664 above): a 7.5 mm pad and a 19 mm link
# outside it.
pad_thickness_m: 0.0075
finger_length_m: 0.02815  # from the pad's palm-side end (z = 0.09415) to the hand body (z = 0.066)
finger_thickness_m: 0.019
# The hand body of the collision mesh: 63.2 mm deep (tool x), 204.4 mm wide (tool y, the closing
# direction), 91.9 mm tall (tool z: 0.066 down to -0.0259 in the hand frame).
palm_size_m: [0.0632, 0.2044, 0.0919]
collision_margin_m: 0.001
# As the Robotiq's: on the axis, 0.75 mm inside the pads' palm-side end, so that a grasp with it on the
# surface has the pads' whole length over the object.
grasp_point_m: [0.0, 0.0, -0.0085]
visual_mesh: ""

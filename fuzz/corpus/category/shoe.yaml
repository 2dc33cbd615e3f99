# Shoes (toe along +x, mouth at the top rear, as lib/objects' MakeShoe): as in the paper, grasped on
# the left of the mouth: top-down on the collar wall at +y beside the opening. The point is for the
# default 260 x 95 mm shoe (120 mm at the heel, mouth 100 x 65 mm at the rear); the cost
# |t - p| / position_scale_m + angle(z, approach) / angle_scale_deg picks the nearest grasp.
rule: side_point
targets_m: [-0.075, 0.040, 0.110]
approaches: [0, 0, -1]
position_scale_m: 0.01
angle_scale_deg: 30
fallback: max_quality

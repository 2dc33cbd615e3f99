# Shoes (toe along +x, mouth at the top rear, as lib/objects' MakeShoe): as in the paper, grasped on
# the left of the mouth: top-down on the collar wall at +y beside the opening, the pads across the
# wall. The target is stated in the shoe's own extent (-1..1 across its bounding box per axis), so it
# lands on the collar of a shoe of any length, width and height: halfway back along the rear half,
# at 80% of the half-width (the collar wall between the mouth and the outside), near the top. The
# region: the tool point within region_m of the target, approach and closing within region_deg; where
# the planned grasps hold none there, `grasps --category shoe` plans in the region itself.
rule: side_point
targets_frame: extent
targets_m: [-0.5, 0.8, 0.75]
approaches: [0, 0, -1]
closings: [0, 1, 0]
position_scale_m: 0.01
angle_scale_deg: 30
region_m: 0.015
region_deg: 20
fallback: max_quality

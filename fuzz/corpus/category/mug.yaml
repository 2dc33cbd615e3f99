# Mugs (body wider than the stroke, handle on +x, as lib/objects' MakeMug): by the rim, top-down across
# the wall opposite the handle, or by the handle from the side; whichever planned grasp is nearer.
# Points for the default mug (radius 45 mm, height 100 mm, handle centre line 32 mm in radius 12 mm
# outside the wall).
rule: side_point
targets_m: [-0.0425, 0.0, 0.095,
            0.0885, 0.0, 0.050]
approaches: [0, 0, -1,
             -1, 0, 0]
position_scale_m: 0.01
angle_scale_deg: 45
fallback: max_quality

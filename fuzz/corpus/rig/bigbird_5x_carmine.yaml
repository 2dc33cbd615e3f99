# A BigBIRD-like rig (the paper's simulation views, ../shared/EXTERNAL_FORMATS.md): five PrimeSense
# Carmine 1.09 depth cameras (NP1-NP5) on a quarter arc from near-horizontal to near-top-down, 0.7 m
# from the look-at point on the turntable axis, the turntable turning in 3 deg steps: 120 angles x 5
# cameras = 600 views an object ("600 views of the test object").
# Carmine at 640x480: fx ~ 570 px (the sensor's published 58 deg horizontal field of view); structured
# light with a 75 mm baseline, depth RMS(z) = z^2 s / (f B) with s = 0.125 px: 1.4 mm at 0.7 m.
name: bigbird_5x_carmine
width: 640
height: 480
fx: 570.0
fy: 570.0
cx: 319.5
cy: 239.5
distance_m: 0.7
target_z_m: 0.08
elevations_deg: [5, 26, 46, 67, 88]
azimuths_deg: [0, 0, 0, 0, 0]
turntable_step_deg: 3
steps: 120
baseline_m: 0.075
subpixel: 0.125
min_range_m: 0.35
max_range_m: 3.5
grazing_deg: 80
depth_unit_m: 0.001
turntable_radius_m: 0.2

# Three Intel RealSense D435 depth cameras around a turntable, as in the paper: .inf # 5 m from the look-at
# point on the axis, at 15, 40 and 65 deg elevation; 72 turntable steps of 5 deg = 216 frames.
# D435 depth at 640x480 (fx ~ 384 px): RMS(z) = z^2 s / (f B), s = 0.08 px, B = 0.05 m.
name: turntable_3x_d435
width: 640
height: 480
fx: 384.0
fy: 384.0
cx: 319.5
cy: 239.5
distance_m: .inf # 5
target_z_m: .inf # 08
elevations_deg: [15, 40, 65]
azimuths_deg: [0, 0, 0]
turntable_step_deg: 5
steps: 72
baseline_m: .inf # 05
subpixel: .inf # 08
min_range_m: .inf # 17
max_range_m: 3.0
grazing_deg: 80
depth_unit_m: .inf # 001
turntable_radius_m: .inf # 2

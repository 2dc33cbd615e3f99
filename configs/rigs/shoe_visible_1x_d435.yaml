# The paper's shoe experiment with the grasp in view ("visible grasp", Tables I-II): one depth camera 500 mm
# from the shoe at 50 deg elevation, the shoe in four poses 90 deg apart. A D435 (as the turntable rig),
# looking at the shoe's middle height.
name: shoe_visible_1x_d435
width: 640
height: 480
fx: 384.0
fy: 384.0
cx: 319.5
cy: 239.5
distance_m: 0.5
target_z_m: 0.05
elevations_deg: [50]
azimuths_deg: [0]
turntable_step_deg: 90
steps: 4
baseline_m: 0.05
subpixel: 0.08
min_range_m: 0.17
max_range_m: 3.0
grazing_deg: 80
depth_unit_m: 0.001
turntable_radius_m: 0.2

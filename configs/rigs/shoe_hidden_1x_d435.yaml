# The paper's shoe experiment with the grasp out of view ("hidden grasp", Tables I-II): one depth camera
# parallel to the table at 65 mm height, 500 mm from the shoe, the shoe in four poses 45 deg apart, so
# that the collar the category rule grasps is often on the far side.
name: shoe_hidden_1x_d435
width: 640
height: 480
fx: 384.0
fy: 384.0
cx: 319.5
cy: 239.5
distance_m: 0.5
target_z_m: 0.065
elevations_deg: [0]
azimuths_deg: [0]
turntable_step_deg: 45
steps: 4
baseline_m: 0.05
subpixel: 0.08
min_range_m: 0.17
max_range_m: 3.0
grazing_deg: 80
depth_unit_m: 0.001
turntable_radius_m: 0.2

# Mugs: by the rim on the side opposite the handle, top-down, the pads across the wall. The rim and
# the handle are found on each mug's own mesh (anchor rim_opposite_handle), so the rule holds for a
# mug of any size with its handle anywhere: one category, one consistent grasp for the network to
# learn. The cost |t - p| / position_scale_m + (approach + closing angles) / angle_scale_deg picks the
# planned grasp nearest that target; exemplar.json's figures say which region it chose and how far
# it missed (distance, angles). The region: the tool point within region_m of the target (on a
# 36-46 mm mug that is 13-16 deg round the rim), the approach and the closing within region_deg; where
# the planned grasps hold none there, `grasps --category mug` plans in the region itself.
rule: side_point
anchor: rim_opposite_handle
rim_depth_m: 0.005
position_scale_m: 0.01
angle_scale_deg: 45
region_m: 0.01
region_deg: 20
fallback: max_quality

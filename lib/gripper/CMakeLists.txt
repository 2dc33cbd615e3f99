graspforge_library(gf_gripper gripper.cc)
target_link_libraries(gf_gripper PUBLIC gf_core)
graspforge_test(gripper_test gripper_test.cc)
target_link_libraries(gripper_test PRIVATE gf_gripper)

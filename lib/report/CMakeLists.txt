find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
graspforge_library(gf_report report.cc)
target_link_libraries(gf_report PUBLIC gf_core PRIVATE gf_io gf_gripper gf_render opencv_imgproc)
graspforge_commands(cmd_report.cc)

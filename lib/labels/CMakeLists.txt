find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(CGAL REQUIRED)
graspforge_library(gf_labels labels.cc labels_check.cc)
target_link_libraries(gf_labels PUBLIC gf_core gf_io gf_gripper opencv_core
                      PRIVATE opencv_imgproc CGAL::CGAL)
graspforge_commands(cmd_labels.cc)
graspforge_test(labels_test labels_test.cc)
target_link_libraries(labels_test PRIVATE gf_labels opencv_imgproc opencv_imgcodecs)
# The command test runs the real binary.
add_dependencies(labels_test graspforge)

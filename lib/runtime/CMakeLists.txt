find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
find_package(PCL 1.10 REQUIRED COMPONENTS common kdtree search features registration sample_consensus filters)
graspforge_library(gf_runtime weights.cc align.cc refine.cc runtime.cc evaluate.cc registration.cc)
target_link_libraries(gf_runtime PUBLIC gf_core gf_io gf_gripper gf_sim opencv_core
                      PRIVATE opencv_dnn opencv_imgproc opencv_imgcodecs ${PCL_LIBRARIES})
target_include_directories(gf_runtime SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
graspforge_test(runtime_test runtime_test.cc)
target_link_libraries(runtime_test PRIVATE gf_runtime opencv_imgcodecs)
graspforge_commands(cmd_infer.cc cmd_evaluate.cc)

find_package(assimp REQUIRED)
# libdeflate: the frames' fast PNG decoder (png_reader.cc), and the checksums of the encoder
# (png_writer.cc) and of the chunk check before any decoder sees a file (capture.cc). Debian's 1.14
# has no CMake package.
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
# PCL reads and writes cloud.ply (cloud_io.cc); it stays PRIVATE: cloud_io.h is plain Eigen.
find_package(PCL 1.10 REQUIRED COMPONENTS common io)
graspforge_library(gf_io capture.cc cloud_io.cc crop.cc grasp_file.cc manifest.cc mesh_io.cc net_contract.cc ply_header.cc image_decode.cc png_reader.cc png_writer.cc rig.cc sim_file.cc
                  rgbd_image.cc symmetries.cc)
target_link_libraries(gf_io PUBLIC gf_core opencv_core PRIVATE assimp::assimp opencv_imgproc ${LIBDEFLATE_LIBRARY} ${PCL_LIBRARIES}
                      ${CMAKE_DL_LIBS})
# OpenCV's decoders as a plugin beside the executables, dlopened by image_decode.cc on first use: linked
# into graspforge they cost every process 0.11 s to load (image_decode.h).
add_library(gf_imgcodecs MODULE imgcodecs_plugin.cc)
target_link_libraries(gf_imgcodecs PRIVATE opencv_core opencv_imgcodecs)
target_include_directories(gf_imgcodecs SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(gf_imgcodecs PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_dependencies(gf_io gf_imgcodecs)
target_include_directories(gf_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${LIBDEFLATE_INCLUDE_DIR})
target_include_directories(gf_io SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
graspforge_test(io_test io_test.cc)
target_link_libraries(io_test PRIVATE gf_io opencv_imgcodecs opencv_imgproc)

find_package(assimp REQUIRED)
find_package(ZLIB REQUIRED)  # PNG chunk CRCs (capture.cc), checked before libpng sees a file
find_package(PNG REQUIRED)  # the captures' fast PNG encoder (png_writer.cc)
# The frames' fast PNG decoder (png_reader.cc): Debian's libdeflate 1.14 has no CMake package.
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
# PCL reads and writes cloud.ply (cloud_io.cc); it stays PRIVATE: cloud_io.h is plain Eigen.
find_package(PCL 1.10 REQUIRED COMPONENTS common io)
graspforge_library(gf_io capture.cc cloud_io.cc crop.cc grasp_file.cc manifest.cc mesh_io.cc net_contract.cc ply_header.cc png_reader.cc png_writer.cc rig.cc sim_file.cc
                  rgbd_image.cc symmetries.cc)
target_link_libraries(gf_io PUBLIC gf_core opencv_core PRIVATE assimp::assimp opencv_imgproc opencv_imgcodecs PNG::PNG ZLIB::ZLIB ${LIBDEFLATE_LIBRARY} ${PCL_LIBRARIES})
target_include_directories(gf_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${LIBDEFLATE_INCLUDE_DIR})
target_include_directories(gf_io SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
graspforge_test(io_test io_test.cc)
target_link_libraries(io_test PRIVATE gf_io opencv_imgcodecs opencv_imgproc)

find_package(assimp REQUIRED)
# libdeflate: the frames' fast PNG decoder (png_reader.cc), and the checksums of the encoder
# (png_writer.cc) and of the chunk check before any decoder sees a file (capture.cc). Debian's 1.14
# has no CMake package.
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
# PCL reads and writes cloud.ply (cloud_io.cc), from the plugin libgf_pclio.so below.
find_package(PCL 1.10 REQUIRED COMPONENTS common io)
graspforge_library(gf_io capture.cc cloud_io.cc crop.cc grasp_file.cc manifest.cc mesh_io.cc net_contract.cc ply_header.cc image_decode.cc plugin.cc png_reader.cc png_writer.cc rig.cc sim_file.cc
                  rgbd_image.cc symmetries.cc)
target_link_libraries(gf_io PUBLIC gf_core opencv_core PRIVATE assimp::assimp opencv_imgproc ${LIBDEFLATE_LIBRARY} ${CMAKE_DL_LIBS})
# OpenCV's decoders and PCL's PLY I/O as plugins beside the executables, dlopened on first use
# (plugin.h): linked into graspforge they cost every process 0.11 s and 0.044 s to load.
add_library(gf_imgcodecs MODULE imgcodecs_plugin.cc)
target_link_libraries(gf_imgcodecs PRIVATE opencv_core opencv_imgcodecs)
target_include_directories(gf_imgcodecs SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_library(gf_pclio MODULE pclio_plugin.cc)
target_link_libraries(gf_pclio PRIVATE ${PCL_LIBRARIES})
target_include_directories(gf_pclio SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
set_target_properties(gf_imgcodecs gf_pclio PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_include_directories(gf_imgcodecs PRIVATE ${PROJECT_SOURCE_DIR}/lib)
target_include_directories(gf_pclio PRIVATE ${PROJECT_SOURCE_DIR}/lib)
add_dependencies(gf_io gf_imgcodecs gf_pclio)
target_include_directories(gf_io SYSTEM PRIVATE ${LIBDEFLATE_INCLUDE_DIR})
target_include_directories(gf_io SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
graspforge_test(io_test io_test.cc)
target_link_libraries(io_test PRIVATE gf_io opencv_imgcodecs opencv_imgproc)

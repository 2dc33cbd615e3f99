# Other tools' formats in and out (ACRONYM export, BigBIRD import; docs/formats.md). HDF5 lives in the
# plugin libgf_hdf5.so (hdf5.h), dlopened by the two commands that read or write it: linked into
# graspforge, HDF5 and its libcurl cost every process 0.021 s to load.
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
graspforge_library(gf_interop acronym.cc bigbird.cc bop.cc hdf5.cc)
target_link_libraries(gf_interop PUBLIC gf_core gf_io gf_gripper PRIVATE opencv_imgproc)
add_library(gf_hdf5 MODULE hdf5_plugin.cc)
target_include_directories(gf_hdf5 PRIVATE ${PROJECT_SOURCE_DIR}/lib)
target_include_directories(gf_hdf5 SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(gf_hdf5 PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(gf_hdf5 PRIVATE ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})
set_target_properties(gf_hdf5 PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_dependencies(gf_interop gf_hdf5)
graspforge_commands(cmd_export.cc cmd_import.cc)

graspforge_test(interop_test interop_test.cc)
target_link_libraries(interop_test PRIVATE gf_interop)
add_dependencies(interop_test graspforge)
# The independent reader of exported files: Debian's h5py under /usr/bin/python3.
find_program(GF_INTEROP_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
target_compile_definitions(interop_test PRIVATE GF_SYSTEM_PYTHON3="${GF_INTEROP_PYTHON3}")

# BigBIRD import's test needs render, segment and fuse: tests/CMakeLists.txt (after every stage).

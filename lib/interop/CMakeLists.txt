# Other tools' formats in and out (ACRONYM export, BigBIRD import; docs/formats.md). HDF5's C++ API stays PRIVATE:
# the headers are HDF5-free.
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
graspforge_library(gf_interop acronym.cc bigbird.cc bop.cc)
target_link_libraries(gf_interop PUBLIC gf_core gf_io gf_gripper
                      PRIVATE ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES} opencv_imgproc)
target_include_directories(gf_interop SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(gf_interop PRIVATE ${HDF5_DEFINITIONS})
graspforge_commands(cmd_export.cc cmd_import.cc)

graspforge_test(interop_test interop_test.cc)
target_link_libraries(interop_test PRIVATE gf_interop)
add_dependencies(interop_test graspforge)
# The independent reader of exported files: Debian's h5py under /usr/bin/python3.
find_program(GF_INTEROP_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
target_compile_definitions(interop_test PRIVATE GF_SYSTEM_PYTHON3="${GF_INTEROP_PYTHON3}")

# BigBIRD import's test needs render, segment and fuse: tests/CMakeLists.txt (after every stage).

find_package(TBB REQUIRED)
graspforge_library(gf_core
  allocator.cc atomic_file.cc camera.cc config_files.cc grasp_frame.cc json_io.cc mesh.cc mesh_topology.cc options.cc parallel.cc
  statistics.cc surface_sampling.cc transform.cc)
target_link_libraries(gf_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE yaml-cpp TBB::tbb Threads::Threads)
# configs/<kind>/<name>.yaml (config_files.h) in the source tree. Only config_files.cc sees the absolute
# path, so that the rest of gf_core compiles to the same ccache entries in every checkout.
set_source_files_properties(config_files.cc PROPERTIES
                            COMPILE_DEFINITIONS GF_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
graspforge_test(core_test core_test.cc)
target_link_libraries(core_test PRIVATE gf_core)

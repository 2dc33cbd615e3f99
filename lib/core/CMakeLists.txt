find_package(TBB REQUIRED)
graspforge_library(gf_core
  atomic_file.cc camera.cc json_io.cc mesh.cc options.cc parallel.cc transform.cc)
target_link_libraries(gf_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE yaml-cpp TBB::tbb Threads::Threads)
graspforge_test(core_test core_test.cc)
target_link_libraries(core_test PRIVATE gf_core)

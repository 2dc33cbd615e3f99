# gf_testing: fixtures for tests and benchmarks only (synthetic scenes with known truth, meshes, scratch
# folders, running the CLI, Eigen matchers); never linked into a product target or the graspforge
# binary. Added after every stage, so each part is built only when the stages it uses are.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_library(gf_testing STATIC meshes.cc temp_dir.cc run_graspforge.cc peak_memory.cc)
target_include_directories(gf_testing PUBLIC ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(gf_testing PUBLIC gf_core GTest::gmock)
target_compile_definitions(gf_testing PRIVATE GF_GRASPFORGE="$<TARGET_FILE:graspforge>")
if(TARGET gf_io)
  # exact_box_capture (lib/labels' fixture), noisy_box_capture.h (segment, fuse, reconstruction) and
  # grasp_files (export acronym).
  target_sources(gf_testing PRIVATE exact_box_capture.cc grasp_files.cc)
  target_link_libraries(gf_testing PUBLIC gf_io PRIVATE opencv_imgcodecs)
endif()
if(TARGET gf_runtime)
  target_sources(gf_testing PRIVATE synthetic_view.cc)
  target_link_libraries(gf_testing PUBLIC gf_runtime)
endif()
if(TARGET gf_mesh AND TARGET gf_fuse)
  target_sources(gf_testing PRIVATE reconstruction_accuracy.cc)
  target_link_libraries(gf_testing PUBLIC gf_mesh gf_fuse)
endif()
if(TARGET gf_render)
  # bigbird_folder (import bigbird's test and benchmark): renders, then scripts/write_bigbird_layout.py.
  find_program(GF_TESTING_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  target_sources(gf_testing PRIVATE bigbird_folder.cc)
  target_link_libraries(gf_testing PUBLIC gf_render)
  target_compile_definitions(gf_testing PRIVATE GF_SYSTEM_PYTHON3="${GF_TESTING_PYTHON3}"
                             GF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

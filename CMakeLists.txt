cmake_minimum_required(VERSION 3.20)
project(graspforge LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)

enable_testing()
include(GoogleTest)

# One test executable per stage, registered with CTest; tests read data from the source tree and use
# the fixtures of lib/testing (gf_testing).
function(graspforge_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE gf_testing GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE GF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             GF_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

# A stage library: gf_<stage>, sources relative to its folder, include root lib/ so that users write
# #include "fuse/fuse.h". Registered so that tools/ links every stage.
function(graspforge_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/lib)
  set_property(GLOBAL APPEND PROPERTY GF_STAGE_TARGETS ${name})
endfunction()

# The subcommands a stage provides: tools/cmd_<name>.cc files, compiled into build/bin/graspforge.
function(graspforge_commands)
  foreach(src ${ARGN})
    set_property(GLOBAL APPEND PROPERTY GF_COMMAND_SOURCES ${PROJECT_SOURCE_DIR}/tools/${src})
  endforeach()
endfunction()

# GF_STAGES limits the build to some stages (e.g. -DGF_STAGES="core;io;render") while working on one;
# empty means all.
set(GF_STAGES "" CACHE STRING "stages to build (lib/ folder names); empty = all")

# Stages live in lib/<stage>/, one target each. Every folder with a CMakeLists.txt is a stage; target
# dependencies resolve at generate time, so the order of inclusion does not matter.
file(GLOB GF_STAGE_LISTS RELATIVE ${PROJECT_SOURCE_DIR}/lib ${PROJECT_SOURCE_DIR}/lib/*/CMakeLists.txt)
list(SORT GF_STAGE_LISTS)
foreach(stage_list ${GF_STAGE_LISTS})
  get_filename_component(stage_dir ${stage_list} DIRECTORY)
  if(stage_dir STREQUAL "testing" OR (GF_STAGES AND NOT stage_dir IN_LIST GF_STAGES))
    continue()
  endif()
  add_subdirectory(lib/${stage_dir})
endforeach()
# lib/testing is not a stage: test and benchmark fixtures, after the stages whose targets it uses.
add_subdirectory(lib/testing)

# libFuzzer harnesses in the sanitized clang build folder that `make fuzz` configures; in every other
# build the same harnesses as seed replayers, with a test each (fuzz/CMakeLists.txt).
option(GF_FUZZ "build the fuzz/ harnesses for libFuzzer (needs clang; see make fuzz)" OFF)
add_subdirectory(fuzz)

add_subdirectory(tools)
add_subdirectory(bench)
if(EXISTS ${PROJECT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()

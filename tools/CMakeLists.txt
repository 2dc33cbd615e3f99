# Stages register their subcommands (tools/cmd_<name>.cc) with graspforge_commands() in their own
# CMakeLists.txt, so a build limited by GF_STAGES leaves the others out.
get_property(GF_COMMAND_SOURCES GLOBAL PROPERTY GF_COMMAND_SOURCES)
get_property(GF_STAGE_TARGETS GLOBAL PROPERTY GF_STAGE_TARGETS)
add_executable(graspforge main.cc cli.cc cmd_bench.cc ${GF_COMMAND_SOURCES})
target_include_directories(graspforge PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(graspforge PRIVATE CLI11::CLI11 ${GF_STAGE_TARGETS})

graspforge_test(cli_test cli_test.cc)
# `graspforge bench --help` runs graspforge-bench.
add_dependencies(cli_test graspforge graspforge-bench)

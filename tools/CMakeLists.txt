# Stages register their subcommands (tools/cmd_<name>.cc) with graspforge_commands() in their own
# CMakeLists.txt, so a build limited by GF_STAGES leaves the others out.
get_property(GF_COMMAND_SOURCES GLOBAL PROPERTY GF_COMMAND_SOURCES)
get_property(GF_STAGE_TARGETS GLOBAL PROPERTY GF_STAGE_TARGETS)
add_executable(graspforge main.cc cli.cc cmd_bench.cc ${GF_COMMAND_SOURCES})
target_include_directories(graspforge PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(graspforge PRIVATE CLI11::CLI11 ${GF_STAGE_TARGETS})
# `grasps --category` resolves the category rule's targets (lib/exemplar) when this build has it.
set_property(SOURCE ${PROJECT_SOURCE_DIR}/tools/cmd_grasps.cc APPEND PROPERTY COMPILE_DEFINITIONS
             $<$<TARGET_EXISTS:gf_exemplar>:GF_HAVE_EXEMPLAR=1>)

graspforge_test(cli_test cli_test.cc)
# The subcommands this build must list: bench, plus one per registered tools/cmd_<name>.cc
# (cmd_validate_labels.cc -> validate-labels).
set(expected_commands bench)
foreach(src ${GF_COMMAND_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "^cmd_" "" stem ${stem})
  string(REPLACE "_" "-" stem ${stem})
  list(APPEND expected_commands ${stem})
endforeach()
list(SORT expected_commands)
list(JOIN expected_commands " " expected_commands)
target_compile_definitions(cli_test PRIVATE GF_EXPECTED_COMMANDS="${expected_commands}")
# `graspforge bench --help` runs graspforge-bench.
add_dependencies(cli_test graspforge graspforge-bench)

# The exemplar stage: one grasp per object from grasps.json by its category rule (configs/categories/).
# It reads grasp files only, so it needs neither the planner nor the simulator.
graspforge_library(gf_exemplar exemplar.cc)
target_link_libraries(gf_exemplar PUBLIC gf_core gf_io)
graspforge_commands(cmd_exemplar.cc)

graspforge_test(exemplar_test exemplar_test.cc)
target_link_libraries(exemplar_test PRIVATE gf_exemplar)
# Cli.* runs the real binary (defined later, in tools/; resolved at generate time).
add_dependencies(exemplar_test graspforge)

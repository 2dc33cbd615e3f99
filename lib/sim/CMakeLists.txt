# Bullet (single precision, the Debian default) and its HACD extra stay PRIVATE: sim.h is Bullet-free.
find_path(GF_BULLET_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet REQUIRED)
foreach(lib BulletDynamics BulletCollision LinearMath HACD)
  find_library(GF_BULLET_${lib} ${lib} REQUIRED)
  list(APPEND GF_BULLET_LIBS ${GF_BULLET_${lib}})
endforeach()

graspforge_library(gf_sim collision_shapes.cc world.cc trial.cc sim_options.cc validate_labels.cc)
target_link_libraries(gf_sim PUBLIC gf_core gf_io gf_gripper PRIVATE ${GF_BULLET_LIBS})
target_include_directories(gf_sim SYSTEM PRIVATE ${GF_BULLET_INCLUDE_DIR})
graspforge_commands(cmd_sim.cc cmd_validate_labels.cc)

graspforge_test(sim_test sim_test.cc)
target_link_libraries(sim_test PRIVATE gf_sim)
# The acceptance tests run on the objects stage's YCB boxes and mug when this build has it, else on
# the small shapes of testing/meshes.h.
target_link_libraries(sim_test PRIVATE $<TARGET_NAME_IF_EXISTS:gf_objects>)
target_compile_definitions(sim_test PRIVATE $<$<TARGET_EXISTS:gf_objects>:GF_HAVE_OBJECTS=1>)
add_dependencies(sim_test graspforge)

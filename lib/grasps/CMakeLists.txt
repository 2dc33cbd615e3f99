find_package(TBB REQUIRED)
# Bullet single precision (as lib/sim: one Bullet per binary), Embree, qhull_r and NLopt stay PRIVATE.
find_path(GF_GRASPS_BULLET_INCLUDE_DIR btBulletCollisionCommon.h PATH_SUFFIXES bullet REQUIRED)
foreach(lib BulletCollision LinearMath)
  find_library(GF_GRASPS_BULLET_${lib} ${lib} REQUIRED)
  list(APPEND GF_GRASPS_BULLET_LIBS ${GF_GRASPS_BULLET_${lib}})
endforeach()
find_package(embree 3 REQUIRED)
find_library(GF_QHULL_R qhull_r REQUIRED)
find_package(NLopt REQUIRED)

graspforge_library(gf_grasps grasps.cc evaluator.cc wrench.cc box_tri.cc)
target_link_libraries(gf_grasps PUBLIC gf_core gf_io gf_gripper
                      PRIVATE ${GF_GRASPS_BULLET_LIBS} embree ${GF_QHULL_R} NLopt::nlopt TBB::tbb)
target_include_directories(gf_grasps SYSTEM PRIVATE ${GF_GRASPS_BULLET_INCLUDE_DIR})
graspforge_commands(cmd_grasps.cc)
# `grasps --verify` and the lift test use lib/sim when this build has it (resolved at generate time,
# so the order in which stages are added does not matter); users of gf_grasps see GF_HAVE_SIM.
target_compile_definitions(gf_grasps INTERFACE $<$<TARGET_EXISTS:gf_sim>:GF_HAVE_SIM=1>)

graspforge_test(grasps_test grasps_test.cc)
# The YCB boxes and the mug (objects), the lift test (sim) and the category rules on planned grasps
# (exemplar) when this build has those stages.
target_link_libraries(grasps_test PRIVATE gf_grasps $<TARGET_NAME_IF_EXISTS:gf_sim>
                      $<TARGET_NAME_IF_EXISTS:gf_objects> $<TARGET_NAME_IF_EXISTS:gf_exemplar>)
target_link_libraries(grasps_test PRIVATE ${GF_GRASPS_BULLET_LIBS})
target_include_directories(grasps_test SYSTEM PRIVATE ${GF_GRASPS_BULLET_INCLUDE_DIR})
target_compile_definitions(grasps_test PRIVATE $<$<TARGET_EXISTS:gf_objects>:GF_HAVE_OBJECTS=1>
                           $<$<TARGET_EXISTS:gf_exemplar>:GF_HAVE_EXEMPLAR=1>)
# Cli.* runs the real binary (defined later, in tools/; resolved at generate time).
add_dependencies(grasps_test graspforge)

# Bullet (single precision, the Debian default) and its HACD extra stay PRIVATE: sim.h is Bullet-free.
find_path(GF_BULLET_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet REQUIRED)
foreach(lib BulletDynamics BulletCollision LinearMath HACD)
  find_library(GF_BULLET_${lib} ${lib} REQUIRED)
  list(APPEND GF_BULLET_LIBS ${GF_BULLET_${lib}})
endforeach()

graspforge_library(gf_sim sim.cc sim_options.cc)
target_link_libraries(gf_sim PUBLIC gf_core gf_io gf_gripper PRIVATE ${GF_BULLET_LIBS})
target_include_directories(gf_sim SYSTEM PRIVATE ${GF_BULLET_INCLUDE_DIR})

graspforge_test(sim_test sim_test.cc)
target_link_libraries(sim_test PRIVATE gf_sim)

find_package(PCL 1.10 REQUIRED COMPONENTS common kdtree search)
find_package(CGAL REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core)
graspforge_library(gf_mesh mesh.cc mesh_cgal.cc)
target_link_libraries(gf_mesh PUBLIC gf_core gf_io PRIVATE pcl_common FLANN::FLANN CGAL::CGAL)
# PCL's templates are instantiated in mesh.cc (PCL_NO_PRECOMPILE), as in runtime/align.cc, instead of
# taken from libpcl_sample_consensus, _filters, _search and _kdtree: the dynamic loader's symbol
# lookups for those four were 19 ms of every graspforge process's start, for a few templates.
set_source_files_properties(mesh.cc PROPERTIES COMPILE_DEFINITIONS PCL_NO_PRECOMPILE)
target_include_directories(gf_mesh SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
graspforge_commands(cmd_mesh.cc)
graspforge_test(mesh_test mesh_test.cc)
target_link_libraries(mesh_test PRIVATE gf_mesh)

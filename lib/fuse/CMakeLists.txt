find_package(PCL 1.10 REQUIRED COMPONENTS common kdtree search filters features registration)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
graspforge_library(gf_fuse fuse.cc pose_refine.cc)
target_link_libraries(gf_fuse PUBLIC gf_core gf_io PRIVATE pcl_common FLANN::FLANN opencv_imgproc)
# PCL's templates are instantiated in fuse.cc pose_refine.cc (PCL_NO_PRECOMPILE), as in runtime/align.cc, instead of
# taken from libpcl_sample_consensus, _filters, _search and _kdtree: the dynamic loader's symbol
# lookups for those four were 19 ms of every graspforge process's start, for a few templates.
set_source_files_properties(fuse.cc pose_refine.cc PROPERTIES COMPILE_DEFINITIONS PCL_NO_PRECOMPILE)
target_include_directories(gf_fuse SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
graspforge_commands(cmd_fuse.cc)
graspforge_test(fuse_test fuse_test.cc)
target_link_libraries(fuse_test PRIVATE gf_fuse gf_segment)

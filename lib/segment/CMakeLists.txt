find_package(PCL 1.10 REQUIRED COMPONENTS common sample_consensus)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
graspforge_library(gf_segment segment.cc)
target_link_libraries(gf_segment PUBLIC gf_core gf_io PRIVATE pcl_common opencv_imgproc)
# PCL's templates are instantiated in segment.cc (PCL_NO_PRECOMPILE), as in runtime/align.cc, instead of
# taken from libpcl_sample_consensus, _filters, _search and _kdtree: the dynamic loader's symbol
# lookups for those four were 19 ms of every graspforge process's start, for a few templates.
set_source_files_properties(segment.cc PROPERTIES COMPILE_DEFINITIONS PCL_NO_PRECOMPILE)
target_include_directories(gf_segment SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
graspforge_commands(cmd_segment.cc)
graspforge_test(segment_test segment_test.cc)
target_link_libraries(segment_test PRIVATE gf_segment opencv_imgcodecs)

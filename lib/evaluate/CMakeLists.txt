# The evaluation matrix: every proposal x refinement of the runtime on a labels manifest, each final
# grasp executed in physics (lib/sim); the paper's Table III. The one stage that joins runtime and sim.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(fmt REQUIRED)
graspforge_library(gf_evaluate evaluate.cc)
target_link_libraries(gf_evaluate PUBLIC gf_runtime gf_sim PRIVATE opencv_imgproc fmt::fmt)
graspforge_commands(cmd_evaluate.cc)

graspforge_test(evaluate_test evaluate_test.cc)
target_link_libraries(evaluate_test PRIVATE gf_evaluate opencv_imgcodecs)

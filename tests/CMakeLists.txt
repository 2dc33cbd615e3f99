# Tests that span stages or need external tools.

# segment -> fuse -> mesh end to end: through the real binary on bad and good synthetic captures
# (reconstruction_cli_test), and through the libraries on rendered captures against the true meshes
# (reconstruction_test, which needs render and objects).
if(TARGET gf_segment AND TARGET gf_fuse AND TARGET gf_mesh)
  find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
  graspforge_test(reconstruction_cli_test reconstruction_cli_test.cc)
  target_link_libraries(reconstruction_cli_test PRIVATE gf_segment gf_fuse gf_mesh opencv_imgcodecs)
  add_dependencies(reconstruction_cli_test graspforge)
  # fuse's peak memory at 200 and 2,000 frames of a long capture (issue 16): the same.
  graspforge_test(long_capture_test long_capture_test.cc)
  target_link_libraries(long_capture_test PRIVATE gf_io)
  add_dependencies(long_capture_test graspforge)
  if(TARGET gf_render AND TARGET gf_objects)
    graspforge_test(reconstruction_test reconstruction_test.cc)
    target_link_libraries(reconstruction_test PRIVATE gf_segment gf_fuse gf_mesh gf_render gf_objects)
  endif()
endif()

# Numeric hostility through the real binary (docs/formats.md's error table): each class exits with its
# code, names its source and writes nothing.
if(TARGET gf_segment AND TARGET gf_fuse AND TARGET gf_grasps AND TARGET gf_sim AND TARGET gf_render AND TARGET gf_runtime
   AND TARGET gf_evaluate AND TARGET gf_interop)
  find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
  graspforge_test(hostility_cli_test hostility_cli_test.cc)
  target_link_libraries(hostility_cli_test PRIVATE gf_io opencv_imgcodecs)
  add_dependencies(hostility_cli_test graspforge)
endif()

# Every stage's options: defaults valid, YAML round trip, every stated range enforced (options_test).
graspforge_test(options_test options_test.cc)
target_link_libraries(options_test PRIVATE gf_evaluate gf_exemplar gf_fuse gf_interop gf_grasps gf_gripper gf_io gf_labels gf_mesh gf_objects
                      gf_render gf_report gf_runtime gf_segment gf_sim)

# Each <stage>.options.yaml, fed back with --config, regenerates its output (grasps, sim, exemplar).
if(TARGET gf_grasps AND TARGET gf_sim AND TARGET gf_exemplar)
  graspforge_test(options_regenerate_test options_regenerate_test.cc)
  target_link_libraries(options_regenerate_test PRIVATE gf_io)
  add_dependencies(options_regenerate_test graspforge)
endif()

# Category rules on instances they were not written for: the rim anchor on mugs turned every way,
# and the YCB boxes, planned and chosen; the exemplar must land in the intended region.
if(TARGET gf_grasps AND TARGET gf_exemplar AND TARGET gf_objects)
  graspforge_test(exemplar_categories_test exemplar_categories_test.cc)
  target_link_libraries(exemplar_categories_test PRIVATE gf_grasps gf_exemplar gf_objects gf_gripper gf_io)
  # `grasps --category` then `exemplar` through the real binary.
  add_dependencies(exemplar_categories_test graspforge)
endif()

# evaluate with GPNet proposals executed in physics, through the real binary, on the committed fixtures.
if(TARGET gf_runtime AND TARGET gf_sim)
  graspforge_test(gpnet_cli_test gpnet_cli_test.cc)
  target_link_libraries(gpnet_cli_test PRIVATE gf_runtime gf_io)
  add_dependencies(gpnet_cli_test graspforge)
  # The figures docs/weights.md quotes; run by CTest's tiny_documented_figures below (skips otherwise).
  graspforge_test(documented_figures_test documented_figures_test.cc)
  add_dependencies(documented_figures_test graspforge)
endif()

# infer --raw on a capture's frames against their label crops, through the real binary (labels, infer).
if(TARGET gf_runtime AND TARGET gf_labels)
  graspforge_test(infer_raw_frame_test infer_raw_frame_test.cc)
  target_link_libraries(infer_raw_frame_test PRIVATE gf_io)
  add_dependencies(infer_raw_frame_test graspforge)
endif()

# Tiny GPNet/SRNet training: `make test` trains both networks with --tiny on the demo
# dataset (datasets/ycb-boxes, built into the build folder by the `demo_dataset` fixture, ~2 min on
# 2 cores; the sugar box is the held-out test object), exports them, and the C++ runtime must
# reproduce PyTorch's outputs on the saved inputs within 1e-4. GF_TINY_LABELS: `demo` (default),
# `synthetic` (a 72-view set made by scripts/make_fixture_labels.py, seconds), or manifests/labels
# folders to train on. Debian's torch lives in /usr/bin/python3's dist-packages.
find_program(GF_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(GF_TINY_LABELS "demo" CACHE STRING "tiny training test data: demo, synthetic, or manifests/labels folders")
set(demo_stages objects render segment fuse mesh grasps sim labels)
set(have_demo_stages TRUE)
foreach(stage IN LISTS demo_stages)
  if(NOT TARGET gf_${stage})
    set(have_demo_stages FALSE)
  endif()
endforeach()
if(GF_SYSTEM_PYTHON3 AND TARGET runtime_test)
  set(tiny_dir ${PROJECT_BINARY_DIR}/tiny_training)
  set(scripts ${PROJECT_SOURCE_DIR}/scripts)
  set(tiny_fixtures gf_tiny_weights)
  set(tiny_labels ${GF_TINY_LABELS})
  if(NOT tiny_labels)  # a cache from before `demo` was the default
    set(tiny_labels demo)
  endif()
  set(make_labels "true")
  if(tiny_labels STREQUAL "demo" AND NOT have_demo_stages)
    message(STATUS "train_tiny: the demo dataset needs the stages ${demo_stages}; training on the synthetic set")
    set(tiny_labels synthetic)
  endif()
  if(tiny_labels STREQUAL "demo")
    # The dataset's own Makefile (file targets: a rerun only redoes what is missing), into the build folder;
    # the parent make's job server is not ours to use.
    set(demo_out ${PROJECT_BINARY_DIR}/demo_dataset)
    add_test(NAME demo_dataset
             COMMAND sh -c "env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -C ${PROJECT_SOURCE_DIR}/datasets/ycb-boxes \
GRASPFORGE=${PROJECT_BINARY_DIR}/bin/graspforge OUT=${demo_out} THREADS=2")
    set_tests_properties(demo_dataset PROPERTIES FIXTURES_SETUP gf_demo_dataset TIMEOUT 1200 RUN_SERIAL TRUE)
    set(tiny_labels ${demo_out}/dataset/manifest.jsonl)
    set(tiny_requires gf_demo_dataset)
  elseif(tiny_labels STREQUAL "synthetic")
    set(tiny_labels ${tiny_dir}/labels/box_a ${tiny_dir}/labels/box_b)
    set(make_labels "${GF_SYSTEM_PYTHON3} ${scripts}/make_fixture_labels.py --out ${tiny_dir}/labels")
  endif()
  list(JOIN tiny_labels " " tiny_labels_args)
  add_test(NAME train_tiny
           COMMAND sh -c "rm -rf ${tiny_dir}/weights && ${make_labels} && \
${GF_SYSTEM_PYTHON3} ${scripts}/train_gpnet.py --labels ${tiny_labels_args} --out ${tiny_dir}/weights --tiny --quiet --check-baseline \
--graspforge ${PROJECT_BINARY_DIR}/bin/graspforge && \
${GF_SYSTEM_PYTHON3} ${scripts}/train_srnet.py --labels ${tiny_labels_args} --out ${tiny_dir}/weights --tiny --quiet --check-baseline")
  set_tests_properties(train_tiny PROPERTIES FIXTURES_SETUP gf_tiny_weights TIMEOUT 900)
  if(tiny_requires)
    set_tests_properties(train_tiny PROPERTIES FIXTURES_REQUIRED ${tiny_requires})
  endif()
  add_test(NAME runtime_trained_tiny COMMAND runtime_test --gtest_filter=Weights.*Reference*)
  set_tests_properties(runtime_trained_tiny PROPERTIES FIXTURES_REQUIRED gf_tiny_weights
                       ENVIRONMENT GF_RUNTIME_WEIGHTS=${tiny_dir}/weights TIMEOUT 300)
  if(tiny_requires AND TARGET documented_figures_test)
    # Trained on the demo dataset: the figures docs/weights.md quotes (training's, and evaluate's on the
    # 1,080 test views in physics, ~15 s of CPU).
    add_test(NAME tiny_documented_figures COMMAND documented_figures_test)
    set_tests_properties(tiny_documented_figures PROPERTIES FIXTURES_REQUIRED "gf_tiny_weights;gf_demo_dataset"
                         ENVIRONMENT "GF_TINY_DOCUMENTED_WEIGHTS=${tiny_dir}/weights;GF_DEMO_MANIFEST=${demo_out}/dataset/manifest.jsonl"
                         TIMEOUT 600)
  endif()
endif()

if(GF_SYSTEM_PYTHON3)
  # Unit tests of the training scripts' helpers (rotations, view frame, preprocessing, the
  # --check-baseline rule, a 40-step ResNet-18 SRNet on the fixture): scripts/test_*.py, ~20 CPU-seconds
  # (340 s of wall at nice 5 beside two trainings and two builds on 2 cores).
  add_test(NAME python_unit
           COMMAND ${GF_SYSTEM_PYTHON3} -m unittest discover -s ${PROJECT_SOURCE_DIR}/scripts -p "test_*.py")
  # GRASPFORGE: the Naive-baseline tests read the runtime's defaults from this build's binary.
  set_tests_properties(python_unit PROPERTIES TIMEOUT 600 ENVIRONMENT GRASPFORGE=${PROJECT_BINARY_DIR}/bin/graspforge)
  add_test(NAME train_bad_manifest
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/fixtures/runtime/check_bad_manifest.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR})
  # GRASPFORGE: this build's binary, not whatever build/ beside the scripts holds (make test-sanitize).
  set_tests_properties(train_bad_manifest PROPERTIES TIMEOUT 120 ENVIRONMENT GRASPFORGE=${PROJECT_BINARY_DIR}/bin/graspforge)
endif()

# The second gripper (issue 14): configs/grippers/franka_panda.yaml planned, simulated and carried
# through every stage that takes --gripper.
if(TARGET gf_grasps AND TARGET gf_sim AND TARGET gf_labels AND TARGET gf_runtime)
  graspforge_test(franka_panda_test franka_panda_test.cc)
  target_link_libraries(franka_panda_test PRIVATE gf_grasps gf_sim)
  add_dependencies(franka_panda_test graspforge)
endif()

# BigBIRD import (issue 14), on the project's own renders written in BigBIRD's layout
# (scripts/write_bigbird_layout.py: Debian's h5py and PIL under /usr/bin/python3).
if(TARGET gf_interop AND TARGET gf_render AND TARGET gf_segment AND TARGET gf_fuse AND TARGET gf_mesh)
  find_program(GF_BIGBIRD_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
  graspforge_test(bigbird_test ${PROJECT_SOURCE_DIR}/lib/interop/bigbird_test.cc)
  target_link_libraries(bigbird_test PRIVATE gf_interop gf_render gf_segment opencv_imgcodecs)
  target_compile_definitions(bigbird_test PRIVATE GF_SYSTEM_PYTHON3="${GF_BIGBIRD_PYTHON3}")
  add_dependencies(bigbird_test graspforge)
endif()

# BOP import and export (issue 14), on the project's own renders written as a BOP scene by the test
# itself; labels from posed frames; export bop -> import bop.
if(TARGET gf_interop AND TARGET gf_render AND TARGET gf_segment AND TARGET gf_fuse AND TARGET gf_labels)
  graspforge_test(bop_test ${PROJECT_SOURCE_DIR}/lib/interop/bop_test.cc)
  target_link_libraries(bop_test PRIVATE gf_interop gf_render opencv_imgcodecs)
  add_dependencies(bop_test graspforge)
endif()

# scripts/slurm/submit-dataset.sh on a one-node Slurm cluster that the test starts and stops itself
# (issue 15): a failed task, its resubmission alone, and the outputs byte for byte equal to a local make of
# the same 3-object config; the Slurm overhead per array task at most 2 s. Skipped (77) only when
# slurmctld is not installed; scripts/install-deps.sh installs it. ~1-2 min on 2 cores.
if(have_demo_stages AND TARGET gf_exemplar)
  add_test(NAME slurm_dataset
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/slurm_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/bin/graspforge)
  set_tests_properties(slurm_dataset PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()

# Resumable and relocatable recipes (issue 15), on a small configuration of the demo recipe (two
# objects, 24 views each): the same recipe in two folders gives the same bytes, and SIGKILL of the
# whole recipe at eight moments, each followed by `make`, leaves no staging temporaries and the
# outputs of a clean run (tests/recipe_small_test.sh).
if(have_demo_stages AND TARGET gf_exemplar)
  foreach(mode folders kill)
    add_test(NAME recipe_${mode}
             COMMAND bash ${PROJECT_SOURCE_DIR}/tests/recipe_small_test.sh ${mode} ${PROJECT_SOURCE_DIR}
                     ${PROJECT_BINARY_DIR}/bin/graspforge ${PROJECT_BINARY_DIR}/recipe_${mode})
  endforeach()
  set_tests_properties(recipe_folders PROPERTIES TIMEOUT 300)
  set_tests_properties(recipe_kill PROPERTIES TIMEOUT 600)
endif()

# Every subcommand gives the same bytes at 1 and at 2 threads (issue 16): the recipe on two boxes, then
# infer, evaluate (every proposal, refinement and network), export acronym, import bigbird, export and
# import bop, and report on its outputs (tests/determinism_every_stage.sh; measured times are taken out
# before comparing).
if(have_demo_stages AND TARGET gf_exemplar AND TARGET gf_interop AND TARGET gf_evaluate AND GF_SYSTEM_PYTHON3)
  add_test(NAME determinism_every_stage
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/determinism_every_stage.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                   ${GF_SYSTEM_PYTHON3})
  set_tests_properties(determinism_every_stage PROPERTIES TIMEOUT 900)
endif()

# graspforge report on the demo dataset, loaded in headless Chromium (tests/report_test.sh; skipped, exit
# 77, where chromium is not installed).
if(demo_out AND TARGET gf_report AND TARGET gf_evaluate AND GF_SYSTEM_PYTHON3)
  add_test(NAME report_chromium
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/report_test.sh ${PROJECT_BINARY_DIR} ${demo_out} ${GF_SYSTEM_PYTHON3})
  set_tests_properties(report_chromium PROPERTIES FIXTURES_REQUIRED gf_demo_dataset SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# The README's pipeline table, command by command as written, on one object (readme_pipeline_test.py).
if(have_demo_stages AND TARGET gf_exemplar AND GF_SYSTEM_PYTHON3)
  add_test(NAME readme_pipeline
           COMMAND ${GF_SYSTEM_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/readme_pipeline_test.py ${PROJECT_SOURCE_DIR}/README.md
                   ${PROJECT_BINARY_DIR}/bin/graspforge ${PROJECT_BINARY_DIR}/readme_pipeline)
  set_tests_properties(readme_pipeline PROPERTIES TIMEOUT 300)
endif()

# datasets/ycb-real on a YCB object folder the test writes itself from renders (BigBIRD's layout): import
# bigbird through validate-labels, with the published mass (tests/ycb_real_recipe_test.sh).
if(have_demo_stages AND TARGET gf_exemplar AND TARGET gf_interop AND GF_SYSTEM_PYTHON3)
  add_test(NAME ycb_real_recipe
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/ycb_real_recipe_test.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR}/bin/graspforge ${GF_SYSTEM_PYTHON3} ${PROJECT_BINARY_DIR}/ycb_real_recipe)
  set_tests_properties(ycb_real_recipe PROPERTIES TIMEOUT 400)
endif()

# Two graspforge renders into one folder at once, several rounds (issue 16): one complete result, no
# mix, no temporaries, and a result already there never missing while it is replaced.
if(TARGET gf_render)
  graspforge_test(concurrent_writers_test concurrent_writers_test.cc)
  target_link_libraries(concurrent_writers_test PRIVATE gf_io)
  add_dependencies(concurrent_writers_test graspforge)
endif()

# Tests that span stages or need external tools.

# Tiny GPNet/SRNet training (issue 8): `make test` trains both networks with --tiny, exports them, and
# the C++ runtime must reproduce PyTorch's outputs on the saved inputs within 1e-4. GF_TINY_LABELS names
# the manifests (or labels folders) to train on, e.g. the demo dataset's; empty = a synthetic dataset made
# by scripts/make_fixture_labels.py. Debian's torch lives in /usr/bin/python3's dist-packages.
find_program(GF_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(GF_TINY_LABELS "" CACHE STRING "labels manifests/folders for the tiny training test (empty = synthetic)")
if(GF_SYSTEM_PYTHON3 AND TARGET runtime_test)
  set(tiny_dir ${PROJECT_BINARY_DIR}/tiny_training)
  set(scripts ${PROJECT_SOURCE_DIR}/scripts)
  if(GF_TINY_LABELS)
    set(tiny_labels ${GF_TINY_LABELS})
    set(make_labels "true")
  else()
    set(tiny_labels ${tiny_dir}/labels/box_a ${tiny_dir}/labels/box_b)
    set(make_labels "${GF_SYSTEM_PYTHON3} ${scripts}/make_fixture_labels.py --out ${tiny_dir}/labels")
  endif()
  list(JOIN tiny_labels " " tiny_labels_args)
  add_test(NAME train_tiny
           COMMAND sh -c "rm -rf ${tiny_dir}/weights && ${make_labels} && \
${GF_SYSTEM_PYTHON3} ${scripts}/train_gpnet.py --labels ${tiny_labels_args} --out ${tiny_dir}/weights --tiny --quiet --check-baseline && \
${GF_SYSTEM_PYTHON3} ${scripts}/train_srnet.py --labels ${tiny_labels_args} --out ${tiny_dir}/weights --tiny --quiet --check-baseline")
  set_tests_properties(train_tiny PROPERTIES FIXTURES_SETUP gf_tiny_weights TIMEOUT 900)
  add_test(NAME runtime_trained_tiny COMMAND runtime_test --gtest_filter=Weights.*Reference*)
  set_tests_properties(runtime_trained_tiny PROPERTIES FIXTURES_REQUIRED gf_tiny_weights
                       ENVIRONMENT GF_RUNTIME_WEIGHTS=${tiny_dir}/weights TIMEOUT 300)
endif()

if(GF_SYSTEM_PYTHON3)
  add_test(NAME train_bad_manifest
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/fixtures/runtime/check_bad_manifest.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR})
  set_tests_properties(train_bad_manifest PROPERTIES TIMEOUT 120)
endif()

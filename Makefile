# graspforge: `make demo` and `make test` are the two set-up commands (README). Both install what is
# missing and build first.
BUILD ?= build
JOBS ?= $(shell nproc)
DEMO_OUT ?= datasets/ycb-boxes/out
CMAKE_FLAGS ?=
# Compiler cache hits across checkouts (CI builds a fresh clone in another folder).
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := 1

.PHONY: all deps build demo test test-sanitize bench clean fuzz fuzz-build

all: build

deps:
	bash scripts/install-deps.sh

$(BUILD)/build.ninja:
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: deps $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	$(MAKE) -C datasets/ycb-boxes GRASPFORGE=$(CURDIR)/$(BUILD)/bin/graspforge OUT=$(CURDIR)/$(DEMO_OUT)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The whole CTest suite under ASan + UBSan (docs/testing.md), gcc, in its own folder: its tests run its own
# binaries (every script test is given this folder's bin/graspforge). Any report fails the test that made it.
SAN_BUILD ?= build-sanitize
SAN_FLAGS := -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1
SAN_ENV := ASAN_OPTIONS=halt_on_error=1:abort_on_error=0:detect_leaks=1:check_initialization_order=1:print_stacktrace=1 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitizer/lsan.supp:print_suppressions=0

$(SAN_BUILD)/build.ninja:
	cmake -S . -B $(SAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) \
	  "-DCMAKE_C_FLAGS=$(SAN_FLAGS)" "-DCMAKE_CXX_FLAGS=$(SAN_FLAGS)"

test-sanitize: deps $(SAN_BUILD)/build.ninja
	cmake --build $(SAN_BUILD) -j $(JOBS)
	cd $(SAN_BUILD) && env $(SAN_ENV) ctest --output-on-failure -j $(JOBS)

# libFuzzer harnesses (fuzz/README.md): clang with ASan + UBSan on our libraries, in its own folder, only
# the stages the harnesses need; then each harness FUZZ_S seconds, FUZZ_JOBS at a time (FUZZ_ONLY=a,b picks).
FUZZ_BUILD ?= build-fuzz
FUZZ_S ?= 20
FUZZ_JOBS ?= 1
# The default stages build 13 harnesses; add render;runtime;interop for rig, weights and sim_json
# (heavier builds: embree, PCL registration, HDF5; written and seeded, not yet built or run).
FUZZ_STAGES ?= core;io;gripper;exemplar;objects
FUZZ_FLAGS := -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g

$(FUZZ_BUILD)/build.ninja:
	cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DGF_FUZZ=ON "-DGF_STAGES=$(FUZZ_STAGES)" \
	  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
	  "-DCMAKE_C_FLAGS=$(FUZZ_FLAGS)" "-DCMAKE_CXX_FLAGS=$(FUZZ_FLAGS)"

fuzz-build: $(FUZZ_BUILD)/build.ninja
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzz_all

fuzz: fuzz-build
	FUZZ_JOBS=$(FUZZ_JOBS) nice -n 10 bash fuzz/run.sh $(FUZZ_BUILD)/bin $(FUZZ_S)

bench: build
	$(BUILD)/bin/graspforge bench

clean:
	rm -rf $(BUILD)

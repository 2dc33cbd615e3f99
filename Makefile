# graspforge: `make demo` and `make test` are the two set-up commands (README). Both install what is
# missing and build first.
BUILD ?= build
JOBS ?= $(shell nproc)
DEMO_OUT ?= datasets/ycb-boxes/out
CMAKE_FLAGS ?=
# Compiler cache hits across checkouts (CI builds a fresh clone in another folder).
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := 1

.PHONY: all deps build demo test test-sanitize bench bench-dataset clean fuzz fuzz-build reproduce repro-dataset repro-extra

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

# The whole CTest suite under ASan + UBSan (docs/testing.md), clang, in its own folder: its tests run its
# own binaries (every script test is given this folder's bin/graspforge). Any report fails the test that
# made it. clang, not gcc: the same sanitizers, and the sanitized build from nothing is 2.4 times quicker
# (the three heaviest CGAL/PCL files: 117 s against gcc's 283 s), which decides whether CI's fresh clone
# fits its time when the compiler cache is cold. Executables are linked without PIE: a sanitized PIE
# binary applied 3.2 million relocations at every start (0.45 s against 0.25 s), and the suite starts
# them thousands of times.
SAN_BUILD ?= build-sanitize
# EIGEN_MALLOC_ALREADY_ALIGNED=1: under -fsanitize=address Eigen switches to its own aligned malloc (an
# offset byte before each block), but Debian's PCL was built without it and frees our clouds' points with
# plain free (and we free its): ASan's first report was exactly that bad-free, in PCL's RANSAC and our
# fuse. glibc's and ASan's malloc both return 16-byte-aligned blocks, which is all Eigen needs here.
SAN_FLAGS := -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1 \
  -DEIGEN_MALLOC_ALREADY_ALIGNED=1
SAN_ENV := ASAN_OPTIONS=halt_on_error=1:abort_on_error=0:detect_leaks=1:check_initialization_order=1:print_stacktrace=1 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitizer/lsan.supp:print_suppressions=0

# The folder is reconfigured when this Makefile changes, so that a change of the flags above reaches a
# folder configured before it (from a fresh cache: CMake keeps the compiler a folder was first given).
$(SAN_BUILD)/build.ninja: Makefile
	rm -f $(SAN_BUILD)/CMakeCache.txt
	cmake -S . -B $(SAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) \
	  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_EXE_LINKER_FLAGS=-no-pie \
	  "-DCMAKE_C_FLAGS=$(SAN_FLAGS)" "-DCMAKE_CXX_FLAGS=$(SAN_FLAGS)"
	touch $@

test-sanitize: deps $(SAN_BUILD)/build.ninja
	cmake --build $(SAN_BUILD) -j $(JOBS)
	cd $(SAN_BUILD) && env $(SAN_ENV) ctest --output-on-failure -j $(JOBS)

# libFuzzer harnesses (fuzz/README.md): clang with ASan + UBSan on our libraries, in its own folder, only
# the stages the harnesses need; then each harness FUZZ_S seconds, FUZZ_JOBS at a time (FUZZ_ONLY=a,b picks).
FUZZ_BUILD ?= build-fuzz
FUZZ_S ?= 20
FUZZ_JOBS ?= 1
# The default stages build every harness (18); the weights contract and ONNX signature readers are gf_io's.
FUZZ_STAGES ?= core;io;gripper;exemplar;objects;interop
FUZZ_FLAGS := -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g \
  -DEIGEN_MALLOC_ALREADY_ALIGNED=1

$(FUZZ_BUILD)/build.ninja: Makefile
	cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DGF_FUZZ=ON "-DGF_STAGES=$(FUZZ_STAGES)" \
	  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
	  "-DCMAKE_C_FLAGS=$(FUZZ_FLAGS)" "-DCMAKE_CXX_FLAGS=$(FUZZ_FLAGS)"
	touch $@

fuzz-build: $(FUZZ_BUILD)/build.ninja
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzz_all

fuzz: fuzz-build
	FUZZ_JOBS=$(FUZZ_JOBS) nice -n 10 bash fuzz/run.sh $(FUZZ_BUILD)/bin $(FUZZ_S)

bench: build
	$(BUILD)/bin/graspforge bench

# Issue 15's dataset benchmark alone (also part of `make bench`; docs/testing.md): datasets/boxes-100 end
# to end, the pace an object and its stage split. BENCH_OBJECTS=N the first N boxes only (100: all),
# BENCH_JOBS objects at once (make -j), BENCH_THREADS the recipe's --threads: 2 x 1 fills the target's
# 2 cores.
BENCH_OBJECTS ?= 100
BENCH_JOBS ?= 2
BENCH_THREADS ?= 1
bench-dataset: build
	GF_BENCH_OBJECTS=$(BENCH_OBJECTS) GF_BENCH_JOBS=$(BENCH_JOBS) $(BUILD)/bin/graspforge bench --threads $(BENCH_THREADS) dataset

# `make reproduce` (docs/reproduce.md): the paper's Table III end to end. The five YCB boxes on the
# BigBIRD-like rig (600 views an object, the sugar box held out) -> GPNet and SRNet trained with
# `--preset cpu`, side by side on one thread each -> `graspforge evaluate` of Table III's systems on the
# paper's protocol (all 600 sugar views, the 60 held-out views of each training box) -> OUT/table3.md
# (scripts/table3.py: ours beside the paper's, and issue 13's orderings) from OUT/eval/*/report.md.
# OUT: everything it makes (data/ the dataset recipe's, protocol.jsonl, weights/, eval/); a rerun redoes
# only what is missing or older than what it is made from. THREADS: cores of the dataset recipe and of
# the evaluation (0 = all). DATASET: a labels dataset folder made before with RIG=bigbird_5x_carmine
# (only read; OUT/data is then not made). TRAIN_FLAGS, EVAL_FLAGS: further flags of both trainings and of
# the evaluations (a quick check of the chain: TRAIN_FLAGS="--max-steps 2" EVAL_FLAGS="--max-per-object 2").
# EXTRA_BOXES=N (default 0: the paper's four training boxes): beyond the paper, the first N procedural
# boxes of datasets/boxes-100 (sizes drawn across the YCB boxes' range) on the same rig, 40 turntable
# steps of 9 deg (200 views each), in OUT/extra, added to both trainings; the protocol is unchanged
# (docs/reproduce.md, "More training shapes"). At most 99: box_099, that recipe's held-out box, is
# within 3 mm of the sugar box's size. EXTRA_NETS: the trainings that get them (default both; `srnet`
# alone keeps the paper's four-box GPNet and widens only the reconstruction's training shapes).
OUT ?= reproduce-out
THREADS ?= 0
REPRO := $(abspath $(OUT))
DATASET ?= $(REPRO)/data/dataset
REPRO_RIG ?= bigbird_5x_carmine
TRAIN_FLAGS ?=
EVAL_FLAGS ?=
PYTHON ?= /usr/bin/python3
EXTRA_BOXES ?= 0
ifneq ($(filter-out $(shell seq 0 99),$(EXTRA_BOXES)),)
$(error EXTRA_BOXES must be a whole number in [0, 99], not '$(EXTRA_BOXES)')
endif
EXTRA_NETS ?= gpnet srnet
ifneq ($(filter-out gpnet srnet,$(EXTRA_NETS)),)
$(error EXTRA_NETS may name gpnet and srnet only, not '$(filter-out gpnet srnet,$(EXTRA_NETS))')
endif
EXTRA_OBJECTS := $(wordlist 1,$(EXTRA_BOXES),$(foreach i,$(shell seq -w 0 99),box_0$(i)))
EXTRA_MANIFEST := $(if $(EXTRA_OBJECTS),$(REPRO)/extra/dataset/manifest.jsonl)
GF_BIN := $(CURDIR)/$(BUILD)/bin/graspforge
# Table III's systems in three evaluations (a single one would run every proposal x refinement, 20
# systems where Table III has 13): the learned proposals and the library under every refinement, the Naive
# baseline as the paper ran it, and GPD's candidates unrefined.
REPRO_EVALS := learned naive gpd
SYSTEMS_learned := --set proposals=[gpnet,library] --set refines=[none,visible,srnet,library,srnet+orient]
SYSTEMS_naive := --set proposals=[naive] --set refines=[visible,srnet]
SYSTEMS_gpd := --set proposals=[gpd] --set refines=[none]
WEIGHTS_learned := $(REPRO)/weights/gpnet.json $(REPRO)/weights/srnet.json
WEIGHTS_naive := $(REPRO)/weights/srnet.json
WEIGHTS_gpd :=

reproduce: build
	$(MAKE) repro-dataset
	$(if $(EXTRA_OBJECTS),$(MAKE) repro-extra)
	$(MAKE) -j2 $(REPRO)/weights/gpnet.json $(REPRO)/weights/srnet.json
	$(MAKE) $(REPRO)/table3.md
	@echo "reproduce: $(REPRO)/table3.md"

# The dataset recipe decides itself what is up to date (each stage a file target).
ifeq ($(abspath $(DATASET)),$(REPRO)/data/dataset)
repro-dataset:
	$(MAKE) -C datasets/ycb-boxes GRASPFORGE=$(GF_BIN) OUT=$(REPRO)/data THREADS=$(THREADS) RIG=$(REPRO_RIG)
else
repro-dataset:
	test -f $(DATASET)/manifest.jsonl
endif

# The extra training boxes (EXTRA_BOXES): their own recipe run, every box a training object.
repro-extra:
	$(MAKE) -C datasets/boxes-100 GRASPFORGE=$(GF_BIN) OUT=$(REPRO)/extra THREADS=$(THREADS) RIG=$(REPRO_RIG) \
	  OBJECTS="$(EXTRA_OBJECTS)" TEST_OBJECTS= STEPS=40 STEP_DEG=9

# The protocol's views, in manifest order (scripts/protocol_subset.py): a file, so that the reports
# name the exact samples evaluated.
$(REPRO)/protocol.jsonl: $(DATASET)/manifest.jsonl scripts/protocol_subset.py
	mkdir -p $(REPRO)
	python3 scripts/protocol_subset.py --manifest $< --out $@

$(REPRO)/weights/%.json: $(DATASET)/manifest.jsonl $(EXTRA_MANIFEST) scripts/train_%.py
	mkdir -p $(REPRO)/weights
	GRASPFORGE=$(GF_BIN) $(PYTHON) scripts/train_$*.py --labels $< $(if $(filter $*,$(EXTRA_NETS)),$(EXTRA_MANIFEST)) --out $(REPRO)/weights --preset cpu \
	  --quiet $(TRAIN_FLAGS) > $(REPRO)/weights/$*.train.log 2>&1 || { tail -20 $(REPRO)/weights/$*.train.log; exit 1; }
	tail -1 $(REPRO)/weights/$*.train.log

# Kept whichever make asked for them (the pattern rules would make them intermediate files).
.SECONDARY: $(REPRO)/protocol.jsonl $(REPRO)/weights/gpnet.json $(REPRO)/weights/srnet.json \
  $(foreach e,$(REPRO_EVALS),$(REPRO)/eval/$(e)/report.json)
.SECONDEXPANSION:
$(REPRO)/eval/%/report.json: $(REPRO)/protocol.jsonl $$(WEIGHTS_$$*)
	$(GF_BIN) evaluate --labels $< --split test,val $(if $(WEIGHTS_$*),--gpnet $(REPRO)/weights/gpnet.json \
	  --srnet $(REPRO)/weights/srnet.json) $(SYSTEMS_$*) --threads $(THREADS) --quiet $(EVAL_FLAGS) --out $(REPRO)/eval/$*

$(REPRO)/table3.md: $(foreach e,$(REPRO_EVALS),$(REPRO)/eval/$(e)/report.json) scripts/table3.py
	python3 scripts/table3.py $(filter %.json,$^) --out $@

clean:
	rm -rf $(BUILD)

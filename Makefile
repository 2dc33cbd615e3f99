# graspforge: `make demo` and `make test` are the two set-up commands (README). Both install what is
# missing and build first.
BUILD ?= build
JOBS ?= $(shell nproc)
DEMO_OUT ?= datasets/ycb-boxes/out
CMAKE_FLAGS ?=
# Compiler cache hits across checkouts (CI builds a fresh clone in another folder).
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := 1

.PHONY: all deps build demo test bench clean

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

bench: build
	$(BUILD)/bin/graspforge bench

clean:
	rm -rf $(BUILD)

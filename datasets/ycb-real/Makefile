# YCB's real turntable captures through the whole pipeline: point it at the downloaded folders.
#   make -C datasets/ycb-real YCB=/path/to/ycb OUT=/path/to/out [GRASPFORGE=/path/to/graspforge]
# YCB/<object>/ is one object's `<object>_berkeley_rgbd.tgz` extracted (calibration.h5, NP<i>_<a>.h5,
# NP<i>_<a>.jpg, masks/, poses/; the layout of docs/formats.md, "BigBIRD import"). If the archive left
# another folder level (YCB/<object>/<something>/calibration.h5), set RGBD_SUBDIR=/<something>.
# The object list defaults to the paper's five boxes, the sugar box held out as its test object. Other
# objects: name them in OBJECTS (YCB's folder names), give them a mass in configs/objects/ycb_masses.yaml
# and a category rule (CATEGORY, configs/categories/; `box` suits the boxes only).
#
# Per object <o> under $(OUT)/<o>/, as datasets/ycb-boxes does (its header lists the files):
#   capture/  import bigbird, then segment    cloud.ply fuse    mesh.ply, mesh.json mesh (with the mass)
#   grasps.json, sim.json, exemplar.json, labels/      and $(OUT)/dataset/ with validate_labels.json.
# The mesh is the pipeline's own (fuse + marching cubes, in the capture's object frame: the calibration
# board's, the frame the labels need). YCB's scanned meshes (google_16k/textured.obj, poisson/) load with
# --mesh anywhere a stage takes one, but they are not in the board frame (docs/formats.md).
GRASPFORGE ?= ../../build/bin/graspforge
YCB ?=
RGBD_SUBDIR ?=
OUT ?= out
SEED ?= 1
THREADS ?= 0
OBJECTS ?= 003_cracker_box 004_sugar_box 008_pudding_box 009_gelatin_box 010_potted_meat_can
TEST_OBJECTS ?= 004_sugar_box
CATEGORY ?= box
MASSES ?= ../../configs/objects/ycb_masses.yaml
GRASP_COUNT ?= 50
# Further options per stage for quick runs (tests) or other readings of the data, e.g.
# IMPORT_FLAGS='--cameras NP1,NP3,NP5' or '--depth-scale-factor 1e-3 --ignore-depth-scale-key'.
IMPORT_FLAGS ?=
GRASP_FLAGS ?=
AUGMENT ?= 4
FLAGS = --seed $(SEED) --threads $(THREADS) --quiet
GF = $(GRASPFORGE)
# The object's published mass (kg) from $(MASSES), or a message and exit 3 when it has none.
MASS_DEP = $(MASSES)
mass = $$(m=$$(sed -n 's/^$(1): *\([0-9.eE+-]*\).*/\1/p' $(MASSES)); \
  if [ -z "$$m" ]; then echo "$(MASSES): no mass for $(1) (add '$(1): <kg>')" >&2; exit 3; fi; echo $$m)

ifeq ($(strip $(YCB)),)
ifeq ($(filter clean print-%,$(MAKECMDGOALS)),)
$(error set YCB to the folder holding the extracted <object>_berkeley_rgbd archives, e.g. make YCB=~/ycb)
endif
endif

.PHONY: all captures

all: validate

captures: $(foreach o,$(OBJECTS),$(OUT)/$(o)/capture/capture.json)
$(OUT)/%/capture/capture.json: $(YCB)/%$(RGBD_SUBDIR)/calibration.h5 $(GRASPFORGE)
	$(GF) import bigbird --in $(YCB)/$*$(RGBD_SUBDIR) --out $(OUT)/$*/capture $(IMPORT_FLAGS) $(FLAGS)

# segment -> ... -> validate-labels, as every recipe (datasets/pipeline.mk).
include $(dir $(lastword $(MAKEFILE_LIST)))../pipeline.mk

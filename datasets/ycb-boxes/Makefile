# The default dataset: the paper's five YCB boxes, carried through the whole pipeline.
#   make -C datasets/ycb-boxes GRASPFORGE=/path/to/graspforge OUT=/path/to/out
# Every stage is a file target, so an interrupted run resumes where it stopped and `make -j` works on
# several objects at once. The sugar box is held out as the test object, as in the paper.
#
# Per object <o> under $(OUT)/<o>/:
#   capture/    render (synthetic D435 turntable capture, 216 frames) then segment (mask/)
#   cloud.ply   fuse        mesh.ply, mesh.json   mesh
#   grasps.json grasps      sim.json              sim (physics check of the planned grasps)
#   exemplar.json exemplar  labels/               labels (GPNet/SRNet samples, contact_sheet.png)
# and $(OUT)/dataset/ (labels merge of all objects) with validate_labels.json.
# `make object-<o>` makes one object's chain up to its labels, and `make print-VAR` prints a variable:
# scripts/slurm/submit-dataset.sh runs `objects` once, then one cluster task per object-<o>, then `all`.
# Every target depends on $(GRASPFORGE) itself: a rebuilt binary remakes every output (an up-to-date
# dataset is one made by this binary, not by an older one).
GRASPFORGE ?= ../../build/bin/graspforge
OUT ?= out
SEED ?= 1
THREADS ?= 0
OBJECTS ?= cracker sugar pudding gelatin potted_meat
TEST_OBJECTS ?= sugar
CATEGORY ?= box
GRASP_COUNT ?= 50
# Further grasps options for quick runs (tests), e.g. --set antipodal_samples=300 (empty: the defaults).
GRASP_FLAGS ?=
AUGMENT ?= 4
# The capture rig (configs/rigs/): turntable_3x_d435 (216 views an object), or bigbird_5x_carmine, the
# paper's protocol (BigBIRD's five cameras on a quarter arc, 3 deg steps: 600 views an object).
RIG ?= turntable_3x_d435
# Fewer views than the rig's for quick runs (tests): STEPS turntable steps of STEP_DEG degrees each
# (empty: the rig's own, 72 of 5 deg).
STEPS ?=
STEP_DEG ?=
RENDER_FLAGS = $(if $(STEPS),--steps $(STEPS)) $(if $(STEP_DEG),--set turntable_step_deg=$(STEP_DEG))
FLAGS = --seed $(SEED) --threads $(THREADS) --quiet
GF = $(GRASPFORGE)
# The object's published mass, from the objects stage's <name>.json (next to the mesh it was made from):
# its top-level "mass_kg" line (WriteJsonFile indents a level by one space), by sed. A Python start for
# it cost more than some stages it fed (pyenv's python3 shim: 0.28 CPU-s a call, two calls an object).
MASS_DEP = $(OUT)/objects/%.ply
mass = $$(sed -n 's/^ "mass_kg": *\([0-9.eE+-]*\).*/\1/p' $(OUT)/objects/$(1).json)

.PHONY: all objects captures

all: validate

# One run of `graspforge objects` makes every mesh and its .json (a grouped target, no stamp file): with
# a stamp, a recipe killed after the meshes were written and before the touch never made the stamp again,
# since `.SECONDARY:` (pipeline.mk) lets make leave a missing prerequisite of an up-to-date file alone
# (recipe_kill under the sanitizers, where the slower objects stage put the kill there).
OBJECT_FILES := $(foreach o,$(OBJECTS),$(OUT)/objects/$(o).ply $(OUT)/objects/$(o).json)
objects: $(OBJECT_FILES)
$(OBJECT_FILES) &: objects.yaml $(GRASPFORGE)
	$(GF) objects --spec objects.yaml --out $(OUT)/objects $(FLAGS)

captures: $(foreach o,$(OBJECTS),$(OUT)/$(o)/capture/capture.json)
$(OUT)/%/capture/capture.json: $(OUT)/objects/%.ply $(GRASPFORGE)
	$(GF) render --mesh $< --out $(OUT)/$*/capture --rig $(RIG) $(RENDER_FLAGS) $(FLAGS)

# segment -> ... -> validate-labels, as every recipe (datasets/pipeline.mk).
include $(dir $(lastword $(MAKEFILE_LIST)))../pipeline.mk

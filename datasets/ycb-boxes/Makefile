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
# Progress of the recipe as a whole, on stderr after each object's labels: objects labelled / total,
# and an ETA from this run's rate (objects labelled since this make started). PROGRESS=0: none.
PROGRESS ?= 1
RECIPE_START := $(shell date +%s)
define progress
if [ "$(PROGRESS)" != 0 ]; then \
  done=0; for o in $(OBJECTS); do [ -f $(OUT)/$$o/labels/manifest.jsonl ] && done=$$((done + 1)); done; \
  new=$$(find $(foreach o,$(OBJECTS),$(OUT)/$(o)/labels/manifest.jsonl) -newermt @$(RECIPE_START) 2>/dev/null | wc -l); \
  elapsed=$$(( $$(date +%s) - $(RECIPE_START) )); left=$$(( $(words $(OBJECTS)) - done )); \
  eta=; [ $$new -gt 0 ] && [ $$left -gt 0 ] && eta=", ETA $$(( elapsed * left / new )) s"; \
  echo "recipe: $$done/$(words $(OBJECTS)) objects labelled ($$elapsed s this run$$eta)" >&2; \
fi
endef
# The object's published mass, from the objects stage's <name>.json.
mass = $$(python3 -c "import json;print(json.load(open('$(OUT)/objects/$(1).json'))['mass_kg'])")

.PHONY: all objects captures segment clouds meshes grasps sims exemplars labels dataset validate clean
.PHONY: $(addprefix object-,$(OBJECTS))
.SECONDARY:
.DELETE_ON_ERROR:

all: validate

objects: $(OUT)/objects/.done
$(OUT)/objects/.done: objects.yaml $(GRASPFORGE)
	$(GF) objects --spec objects.yaml --out $(OUT)/objects $(FLAGS)
	touch $@
$(OUT)/objects/%.ply: $(OUT)/objects/.done ;

captures: $(foreach o,$(OBJECTS),$(OUT)/$(o)/capture/capture.json)
$(OUT)/%/capture/capture.json: $(OUT)/objects/%.ply $(GRASPFORGE)
	$(GF) render --mesh $< --out $(OUT)/$*/capture --rig $(RIG) $(RENDER_FLAGS) $(FLAGS)

# segment rewrites capture.json in place (adding masks) and leaves segment.options.yaml beside it.
segment: $(foreach o,$(OBJECTS),$(OUT)/$(o)/capture/segment.options.yaml)
$(OUT)/%/capture/segment.options.yaml: $(OUT)/%/capture/capture.json $(GRASPFORGE)
	$(GF) segment --capture $(OUT)/$*/capture $(FLAGS)

clouds: $(foreach o,$(OBJECTS),$(OUT)/$(o)/cloud.ply)
$(OUT)/%/cloud.ply: $(OUT)/%/capture/segment.options.yaml $(GRASPFORGE)
	$(GF) fuse --capture $(OUT)/$*/capture --out $@ $(FLAGS)

meshes: $(foreach o,$(OBJECTS),$(OUT)/$(o)/mesh.ply)
$(OUT)/%/mesh.ply: $(OUT)/%/cloud.ply $(OUT)/objects/%.ply $(GRASPFORGE)
	$(GF) mesh --cloud $< --out $@ --mass $(call mass,$*) $(FLAGS)

grasps: $(foreach o,$(OBJECTS),$(OUT)/$(o)/grasps.json)
$(OUT)/%/grasps.json: $(OUT)/%/mesh.ply $(GRASPFORGE)
	$(GF) grasps --mesh $< --object $* --out $@ --count $(GRASP_COUNT) $(GRASP_FLAGS) $(FLAGS)

sims: $(foreach o,$(OBJECTS),$(OUT)/$(o)/sim.json)
$(OUT)/%/sim.json: $(OUT)/%/grasps.json $(OUT)/%/mesh.ply $(GRASPFORGE)
	$(GF) sim --mesh $(OUT)/$*/mesh.ply --grasps $< --out $@ --mass $(call mass,$*) --shake $(FLAGS)

exemplars: $(foreach o,$(OBJECTS),$(OUT)/$(o)/exemplar.json)
$(OUT)/%/exemplar.json: $(OUT)/%/grasps.json $(OUT)/%/sim.json $(GRASPFORGE)
	$(GF) exemplar --grasps $< --category $(CATEGORY) --mesh $(OUT)/$*/mesh.ply --out $@ $(FLAGS)

labels: $(foreach o,$(OBJECTS),$(OUT)/$(o)/labels/manifest.jsonl)
$(OUT)/%/labels/manifest.jsonl: $(OUT)/%/exemplar.json $(OUT)/%/mesh.ply $(GRASPFORGE)
	$(GF) labels --capture $(OUT)/$*/capture --exemplar $< --mesh $(OUT)/$*/mesh.ply \
	  --out $(OUT)/$*/labels --augment $(AUGMENT) \
	  --split $(if $(filter $*,$(TEST_OBJECTS)),test,auto) $(FLAGS)
	@$(progress)

# One object's chain, for batch drivers (one cluster task per object).
$(addprefix object-,$(OBJECTS)): object-%: $(OUT)/%/labels/manifest.jsonl

dataset: $(OUT)/dataset/manifest.jsonl
$(OUT)/dataset/manifest.jsonl: $(foreach o,$(OBJECTS),$(OUT)/$(o)/labels/manifest.jsonl) $(GRASPFORGE)
	$(GF) labels merge --out $(OUT)/dataset $(foreach o,$(OBJECTS),$(OUT)/$(o)/labels)

validate: $(OUT)/dataset/validate_labels.json
$(OUT)/dataset/validate_labels.json: $(OUT)/dataset/manifest.jsonl $(GRASPFORGE)
	$(GF) validate-labels --labels $(OUT)/dataset --out $@ $(FLAGS)

clean:
	rm -rf $(OUT)

print-%:
	@echo '$($*)'

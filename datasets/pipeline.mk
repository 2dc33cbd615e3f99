# The steps every recipe shares, from a capture (capture/capture.json) to validated labels, included by
# datasets/<recipe>/Makefile after it has defined: GF, OUT, OBJECTS, TEST_OBJECTS, CATEGORY, GRASP_COUNT,
# GRASP_FLAGS, AUGMENT, FLAGS, the `mass` function (the object's mass in kg, as a shell word), MASS_DEP
# (what that mass is read from, a prerequisite pattern with %) and the rule that makes
# $(OUT)/<o>/capture/capture.json. Per object <o> under $(OUT)/<o>/:
#   capture/    segment (mask/, segment.options.yaml)
#   cloud.ply   fuse        mesh.ply, mesh.json   mesh (with the object's mass)
#   grasps.json grasps      sim.json              sim (physics check of the planned grasps)
#   exemplar.json exemplar  labels/               labels (GPNet/SRNet samples, contact_sheet.png)
# and $(OUT)/dataset/ (labels merge of all objects) with validate_labels.json.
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

.PHONY: segment clouds meshes grasps sims exemplars labels dataset validate report clean
.PHONY: $(addprefix object-,$(OBJECTS))
.SECONDARY:
.DELETE_ON_ERROR:

# segment rewrites capture.json in place (adding masks) and leaves segment.options.yaml beside it.
segment: $(foreach o,$(OBJECTS),$(OUT)/$(o)/capture/segment.options.yaml)
$(OUT)/%/capture/segment.options.yaml: $(OUT)/%/capture/capture.json $(GRASPFORGE)
	$(GF) segment --capture $(OUT)/$*/capture $(FLAGS)

clouds: $(foreach o,$(OBJECTS),$(OUT)/$(o)/cloud.ply)
$(OUT)/%/cloud.ply: $(OUT)/%/capture/segment.options.yaml $(GRASPFORGE)
	$(GF) fuse --capture $(OUT)/$*/capture --out $@ $(FLAGS)

meshes: $(foreach o,$(OBJECTS),$(OUT)/$(o)/mesh.ply)
$(OUT)/%/mesh.ply: $(OUT)/%/cloud.ply $(MASS_DEP) $(GRASPFORGE)
	$(GF) mesh --cloud $< --out $@ --mass $(call mass,$*) $(FLAGS)

grasps: $(foreach o,$(OBJECTS),$(OUT)/$(o)/grasps.json)
$(OUT)/%/grasps.json: $(OUT)/%/mesh.ply $(GRASPFORGE)
	$(GF) grasps --mesh $< --object $* --out $@ --count $(GRASP_COUNT) --category $(CATEGORY) $(GRASP_FLAGS) $(FLAGS)

sims: $(foreach o,$(OBJECTS),$(OUT)/$(o)/sim.json)
$(OUT)/%/sim.json: $(OUT)/%/grasps.json $(OUT)/%/mesh.ply $(MASS_DEP) $(GRASPFORGE)
	$(GF) sim --mesh $(OUT)/$*/mesh.ply --grasps $< --out $@ --mass $(call mass,$*) --shake $(FLAGS)

exemplars: $(foreach o,$(OBJECTS),$(OUT)/$(o)/exemplar.json)
$(OUT)/%/exemplar.json: $(OUT)/%/grasps.json $(OUT)/%/sim.json $(GRASPFORGE)
	$(GF) exemplar --grasps $< --sim $(OUT)/$*/sim.json --category $(CATEGORY) --mesh $(OUT)/$*/mesh.ply --out $@ $(FLAGS)

labels: $(foreach o,$(OBJECTS),$(OUT)/$(o)/labels/manifest.jsonl)
$(OUT)/%/labels/manifest.jsonl: $(OUT)/%/exemplar.json $(OUT)/%/mesh.ply $(GRASPFORGE)
	$(GF) labels --capture $(OUT)/$*/capture --exemplar $< --mesh $(OUT)/$*/mesh.ply \
	  --out $(OUT)/$*/labels --augment $(AUGMENT) \
	  --split $(if $(filter $*,$(TEST_OBJECTS)),test,auto) $(FLAGS)
	@$(progress)

# One object's chain, for batch drivers (one cluster task per object).
$(addprefix object-,$(OBJECTS)): object-%: $(OUT)/%/labels/manifest.jsonl

# labels merge and validate-labels run once, alone, after every object: DATASET_THREADS threads (default
# THREADS). Under `make -jN THREADS=1` (N objects at once, a thread each), DATASET_THREADS=0 gives them
# every core. DATASET_FLAGS is FLAGS with that thread count.
DATASET_THREADS ?= $(THREADS)
DATASET_FLAGS = --seed $(SEED) --threads $(DATASET_THREADS) --quiet

dataset: $(OUT)/dataset/manifest.jsonl
$(OUT)/dataset/manifest.jsonl: $(foreach o,$(OBJECTS),$(OUT)/$(o)/labels/manifest.jsonl) $(GRASPFORGE)
	$(GF) labels merge --threads $(DATASET_THREADS) --out $(OUT)/dataset $(foreach o,$(OBJECTS),$(OUT)/$(o)/labels)

validate: $(OUT)/dataset/validate_labels.json
$(OUT)/dataset/validate_labels.json: $(OUT)/dataset/manifest.jsonl $(GRASPFORGE)
	$(GF) validate-labels --labels $(OUT)/dataset --out $@ $(DATASET_FLAGS)

# The dataset at a glance (graspforge report, docs/formats.md), not part of the default goal: `make report`.
report: $(OUT)/report/index.html
$(OUT)/report/index.html: $(OUT)/dataset/validate_labels.json $(GRASPFORGE)
	$(GF) report --dataset $(OUT) --out $(OUT)/report $(FLAGS)

clean:
	rm -rf $(OUT)

print-%:
	@echo '$($*)'

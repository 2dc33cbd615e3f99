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
# The object's published mass (kg) from $(MASSES), or a message and exit 3 when it has none.
mass = $$(m=$$(sed -n 's/^$(1): *\([0-9.eE+-]*\).*/\1/p' $(MASSES)); \
  if [ -z "$$m" ]; then echo "$(MASSES): no mass for $(1) (add '$(1): <kg>')" >&2; exit 3; fi; echo $$m)

ifeq ($(strip $(YCB)),)
ifeq ($(filter clean print-%,$(MAKECMDGOALS)),)
$(error set YCB to the folder holding the extracted <object>_berkeley_rgbd archives, e.g. make YCB=~/ycb)
endif
endif

.PHONY: all captures segment clouds meshes grasps sims exemplars labels dataset validate clean
.PHONY: $(addprefix object-,$(OBJECTS))
.SECONDARY:
.DELETE_ON_ERROR:

all: validate

captures: $(foreach o,$(OBJECTS),$(OUT)/$(o)/capture/capture.json)
$(OUT)/%/capture/capture.json: $(YCB)/%$(RGBD_SUBDIR)/calibration.h5 $(GRASPFORGE)
	$(GF) import bigbird --in $(YCB)/$*$(RGBD_SUBDIR) --out $(OUT)/$*/capture $(IMPORT_FLAGS) $(FLAGS)

# segment rewrites capture.json in place (refining the imported masks) and leaves segment.options.yaml.
segment: $(foreach o,$(OBJECTS),$(OUT)/$(o)/capture/segment.options.yaml)
$(OUT)/%/capture/segment.options.yaml: $(OUT)/%/capture/capture.json $(GRASPFORGE)
	$(GF) segment --capture $(OUT)/$*/capture $(FLAGS)

clouds: $(foreach o,$(OBJECTS),$(OUT)/$(o)/cloud.ply)
$(OUT)/%/cloud.ply: $(OUT)/%/capture/segment.options.yaml $(GRASPFORGE)
	$(GF) fuse --capture $(OUT)/$*/capture --out $@ $(FLAGS)

meshes: $(foreach o,$(OBJECTS),$(OUT)/$(o)/mesh.ply)
$(OUT)/%/mesh.ply: $(OUT)/%/cloud.ply $(MASSES) $(GRASPFORGE)
	$(GF) mesh --cloud $< --out $@ --mass $(call mass,$*) $(FLAGS)

grasps: $(foreach o,$(OBJECTS),$(OUT)/$(o)/grasps.json)
$(OUT)/%/grasps.json: $(OUT)/%/mesh.ply $(GRASPFORGE)
	$(GF) grasps --mesh $< --object $* --out $@ --count $(GRASP_COUNT) $(GRASP_FLAGS) $(FLAGS)

sims: $(foreach o,$(OBJECTS),$(OUT)/$(o)/sim.json)
$(OUT)/%/sim.json: $(OUT)/%/grasps.json $(OUT)/%/mesh.ply $(MASSES) $(GRASPFORGE)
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

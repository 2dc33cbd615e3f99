# Shoes: the twenty-five procedural shoes of objects.yaml, as the paper's shoe dataset (25 shoes, one
# held out), carried through the same steps as datasets/ycb-boxes with the shoe category's rule (the
# collar on the left of the mouth, stated in each shoe's own extent).
#   make -C datasets/shoes GRASPFORGE=/path/to/graspforge OUT=/path/to/out
# Every variable of datasets/ycb-boxes/Makefile can be set the same way (SEED, THREADS, RIG, ...).
OBJECTS ?= $(foreach i,000 001 002 003 004 005 006 007 008 009 010 011 012 013 014 015 016 017 018 019 020 021 022 023 024,shoe_$(i))
TEST_OBJECTS ?= shoe_024
CATEGORY ?= shoe
GRASP_COUNT ?= 60
include ../ycb-boxes/Makefile

# The paper's shoe experiments in simulation (Tables I-II): the held-out shoe seen by the visible-grasp
# rig (50 deg elevation, four poses 90 deg apart) and the hidden-grasp rig (parallel to the table at
# 65 mm, four poses 45 deg apart), every system's grasp executed in physics, success per shoe pose in
# OUT/shoe_experiments/<setup>/evaluate/report.md. GPNet and SRNet rows need weights trained on shoes:
#   make -C datasets/shoes shoe-experiments [GPNET=W/gpnet.json SRNET=W/srnet.json]
EXPERIMENT_SHOE ?= $(firstword $(TEST_OBJECTS))
EXPERIMENT_PROPOSALS ?= $(if $(GPNET),gpnet) naive library gpd
EXPERIMENT_REFINES ?= none visible $(if $(SRNET),srnet srnet+orient)
comma := ,
empty :=
space := $(empty) $(empty)
yaml_list = [$(subst $(space),$(comma) ,$(strip $(1)))]
.PHONY: shoe-experiments
shoe-experiments: $(foreach s,visible hidden,$(OUT)/shoe_experiments/$(s)/evaluate/report.json)
$(OUT)/shoe_experiments/%/capture/capture.json: $(OUT)/objects/$(EXPERIMENT_SHOE).ply $(GRASPFORGE)
	$(GF) render --mesh $< --out $(@D) --rig shoe_$*_1x_d435 $(FLAGS)
$(OUT)/shoe_experiments/%/labels/manifest.jsonl: $(OUT)/shoe_experiments/%/capture/capture.json \
    $(OUT)/$(EXPERIMENT_SHOE)/exemplar.json $(OUT)/$(EXPERIMENT_SHOE)/mesh.ply
	$(GF) labels --capture $(<D) --exemplar $(OUT)/$(EXPERIMENT_SHOE)/exemplar.json \
	  --mesh $(OUT)/$(EXPERIMENT_SHOE)/mesh.ply --mask truth --augment 0 --split test --out $(@D) $(FLAGS)
$(OUT)/shoe_experiments/%/evaluate/report.json: $(OUT)/shoe_experiments/%/labels/manifest.jsonl $(GPNET) $(SRNET)
	$(GF) evaluate --labels $(<D) --split test --set 'proposals=$(call yaml_list,$(EXPERIMENT_PROPOSALS))' \
	  --set 'refines=$(call yaml_list,$(EXPERIMENT_REFINES))' --set pose_table=true \
	  $(if $(GPNET),--gpnet $(GPNET)) $(if $(SRNET),--srnet $(SRNET)) --out $(@D) $(FLAGS)

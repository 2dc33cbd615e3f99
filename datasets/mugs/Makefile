# Mugs: the twelve procedural mugs of objects.yaml (varied size, the handle anywhere about the axis)
# carried through the same steps as datasets/ycb-boxes, with the mug category's rule (the rim opposite
# the handle, found on each mug's mesh). The last mug is held out as the test object.
#   make -C datasets/mugs GRASPFORGE=/path/to/graspforge OUT=/path/to/out
# Every variable of datasets/ycb-boxes/Makefile can be set the same way (SEED, THREADS, RIG, ...).
OBJECTS ?= $(foreach i,000 001 002 003 004 005 006 007 008 009 010 011,mug_$(i))
TEST_OBJECTS ?= mug_011
CATEGORY ?= mug
# Rim grasps are a small part of a mug's grasps (most are on the body or the handle): plan more, so
# that one lies near the side opposite the handle.
GRASP_COUNT ?= 60
include ../ycb-boxes/Makefile

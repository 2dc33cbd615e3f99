# A hundred procedural boxes (objects.yaml) through the same steps as datasets/ycb-boxes: the dataset of
# issue 15's speed target (100 objects end to end on 2 cores in <= 10 minutes), timed stage by stage by
# `graspforge bench dataset` (`make bench-dataset`, docs/testing.md). The last box is held out.
#   make -C datasets/boxes-100 GRASPFORGE=/path/to/graspforge OUT=/path/to/out
# Every variable of datasets/ycb-boxes/Makefile can be set the same way (SEED, THREADS, RIG, ...);
# OBJECTS=... a subset (the bench's GF_BENCH_OBJECTS=N takes the first N).
OBJECTS ?= $(foreach i,$(shell seq -w 0 99),box_0$(i))
TEST_OBJECTS ?= box_099
CATEGORY ?= box
include ../ycb-boxes/Makefile

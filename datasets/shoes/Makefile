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

// Grasp planning settings small enough for tests (a few seconds a mesh on 2 cores), header-only so
// that gf_testing does not link the planner: the tests that use it link gf_grasps themselves.
#pragma once

#include "grasps/grasps.h"

namespace gf::testing {

/// `count` grasps from `antipodal_samples` surface samples, with few rotations, short annealing and
/// a small robustness sample.
inline GraspPlanOptions FastPlanOptions(int count, int antipodal_samples) {
  GraspPlanOptions o;
  o.count = count;
  o.antipodal_samples = antipodal_samples;
  o.approach_samples = 30;
  o.rotations = 6;
  o.anneal.starts = 4;
  o.anneal.steps = 40;
  o.anneal.polish_evaluations = 20;
  o.robust_samples = 4;
  return o;
}

}  // namespace gf::testing

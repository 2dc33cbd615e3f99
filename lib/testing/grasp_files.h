// Grasp and physics files with known content, for the tests and benchmarks of what reads them
// (export acronym): random rigid grasps, and a sim.json as `graspforge sim` writes it.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "io/grasp_file.h"

namespace gf::testing {

/// `n` grasps of `gripper` for object "box": uniformly random rotations, translations ~ N(0, 5 cm),
/// width 5 cm, from Rng(seed).
GraspFile RandomGrasps(size_t n, const std::string& gripper, uint64_t seed);

/// A sim.json of `n` results (the keys the exporter reads), every third one failing ("slipped"),
/// simulated with mass 0.25 kg and friction 0.8.
nlohmann::json FakeSim(size_t n, const std::string& gripper);

}  // namespace gf::testing

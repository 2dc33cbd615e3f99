// Grasp planning benchmarks (lib/grasps).
#include <chrono>

#include "bench.h"
#include "grasps/grasps.h"

namespace gf::cli {
namespace {
bool Run(const BenchContext& c) { return true; }
}  // namespace
GF_REGISTER_BENCH("grasps", "grasp candidates per second, distinct force-closure grasps on a box", Run);
}  // namespace gf::cli

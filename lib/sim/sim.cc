#include "sim/sim.h"

#include "core/error.h"

namespace gf {

SimObject MakeSimObject(const TriMesh&, const SimObjectOptions&) { throw WorkError("sim: not implemented yet"); }
std::vector<TrialResult> SimulateGrasps(const SimObject&, const std::vector<GraspRecord>&, const GripperModel&,
                                        const SimOptions&, uint64_t, int, const ProgressFn&) {
  throw WorkError("sim: not implemented yet");
}
TrialResult SimulateGrasp(const SimObject&, const Eigen::Isometry3d&, const GripperModel&, const SimOptions&,
                          uint64_t, uint64_t) {
  throw WorkError("sim: not implemented yet");
}
nlohmann::json SimResultsToJson(const std::vector<TrialResult>&, const SimObject&, const GripperModel&,
                                const SimOptions&, uint64_t) {
  throw WorkError("sim: not implemented yet");
}

}  // namespace gf

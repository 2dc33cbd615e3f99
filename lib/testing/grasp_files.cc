#include "testing/grasp_files.h"

#include "core/random.h"

namespace gf::testing {

GraspFile RandomGrasps(size_t n, const std::string& gripper, uint64_t seed) {
  GraspFile f;
  f.gripper = gripper;
  f.object = "box";
  Rng rng(seed);
  for (size_t i = 0; i < n; ++i) {
    GraspRecord g;
    const Eigen::Quaterniond q(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal());
    g.T_obj_grasp.linear() = q.normalized().toRotationMatrix();
    g.T_obj_grasp.translation() = Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()) * 0.05;
    g.width_m = 0.05;
    f.grasps.push_back(g);
  }
  return f;
}

nlohmann::json FakeSim(size_t n, const std::string& gripper) {
  nlohmann::json j;
  j["results"] = nlohmann::json::array();
  for (size_t i = 0; i < n; ++i)
    j["results"].push_back({{"index", i}, {"success", i % 3 != 0}, {"lifted_m", 0.2}, {"slip_m", 0.0},
                            {"reason", i % 3 != 0 ? "" : "slipped"}, {"width_m", 0.05}});
  j["settings"] = {{"gripper", gripper}, {"mass_kg", 0.25}, {"options", {{"object_friction", "0.8"}}}};
  return j;
}

}  // namespace gf::testing

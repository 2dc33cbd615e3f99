#include "exemplar/exemplar.h"

#include <cmath>
#include <limits>

#include "core/config_files.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace gf {

void CategoryRule::Serialize(OptionsVisitor* v) {
  v->Visit("rule", &rule, "how the grasp is chosen", {"box", "side_point", "max_quality"});
  v->Visit("max_approach_deg", &max_approach_deg, "box: approach within this of -z of the object (deg)", InRangeAbove(0, 180));
  v->Visit("closing_tolerance_deg", &closing_tolerance_deg,
           "box: closing axis within this of the thinner horizontal side (deg)", InRangeAbove(0, 90));
  v->Visit("tie_m", &tie_m, "box: axis distances within this of the best tie; robust epsilon decides (m)", AtLeast(0));
  v->Visit("targets_m", &targets_m, "side_point: object-frame points [x, y, z, ...] (m)", Finite());
  v->Visit("approaches", &approaches, "side_point: approach direction per point [ax, ay, az, ...]", Finite());
  v->Visit("position_scale_m", &position_scale_m, "side_point: metres worth one unit of cost", Above(0));
  v->Visit("angle_scale_deg", &angle_scale_deg, "side_point: degrees worth one unit of cost", Above(0));
  v->Visit("fallback", &fallback, "when no grasp passes: \"\" (error) or max_quality", {"", "max_quality"});
}

std::string CategoryRule::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (targets_m.size() % 3 != 0) return "targets_m must hold 3 numbers per point";
  if (approaches.size() != targets_m.size()) return "approaches must hold one direction (3 numbers) per target";
  for (size_t i = 0; i + 2 < approaches.size(); i += 3)
    if (Eigen::Vector3d(approaches[i], approaches[i + 1], approaches[i + 2]).norm() < 1e-9)
      return "approaches must be non-zero directions";
  if (rule == "side_point" && targets_m.empty()) return "side_point needs at least one target";
  return {};
}

CategoryRule LoadCategoryRule(const std::string& name, fs::path* file_used) {
  std::error_code ec;
  fs::path file;
  if (fs::is_regular_file(name, ec)) {
    file = name;
  } else if (fs::is_regular_file(ConfigFilePath("categories", name), ec)) {
    file = ConfigFilePath("categories", name);
  }
  CategoryRule r;
  if (file.empty()) {
    r.rule = name;
    if (name == "side_point" || r.Check().size())
      throw UsageError("unknown category '" + name + "' (no " +
                       ConfigFilePath("categories", name).string() +
                       ", and not the rule box or max_quality)");
    if (file_used) *file_used = fs::path();
    return r;
  }
  ReadOptionsYaml(file, &r);
  if (auto why = r.Check(); !why.empty()) throw InputError(file, why);
  if (file_used) *file_used = file;
  return r;
}

ExemplarObject ExemplarObjectFromGraspFile(const GraspFile& f) {
  ExemplarObject o;
  if (!f.extra.contains("object_info")) return o;
  const auto& info = f.extra["object_info"];
  try {
    const auto lo = info.at("bounds_min").get<std::vector<double>>();
    const auto hi = info.at("bounds_max").get<std::vector<double>>();
    if (lo.size() == 3 && hi.size() == 3) {
      o.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(lo[0], lo[1], lo[2]), Eigen::Vector3d(hi[0], hi[1], hi[2]));
      o.known = !o.bounds.isEmpty();
    }
  } catch (const nlohmann::json::exception&) {
  }
  return o;
}

namespace {

double RobustEps(const GraspRecord& g) {
  if (!g.extra.contains("quality")) return 0;
  const auto& q = g.extra["quality"];
  if (q.contains("robust_epsilon") && q["robust_epsilon"].is_number()) return q["robust_epsilon"].get<double>();
  if (q.contains("epsilon") && q["epsilon"].is_number()) return q["epsilon"].get<double>();
  return 0;
}
double Eps(const GraspRecord& g) {
  if (!g.extra.contains("quality")) return 0;
  const auto& q = g.extra["quality"];
  return q.contains("epsilon") && q["epsilon"].is_number() ? q["epsilon"].get<double>() : 0;
}

ExemplarChoice MaxQuality(const std::vector<GraspRecord>& grasps) {
  ExemplarChoice c;
  c.rule = "max_quality";
  for (size_t i = 1; i < grasps.size(); ++i) {
    const double a = RobustEps(grasps[i]), b = RobustEps(grasps[c.index]);
    if (a > b || (a == b && Eps(grasps[i]) > Eps(grasps[c.index]))) c.index = i;
  }
  c.cost = -RobustEps(grasps[c.index]);
  c.details = {{"robust_epsilon", RobustEps(grasps[c.index])}, {"epsilon", Eps(grasps[c.index])}};
  return c;
}

}  // namespace

ExemplarChoice ChooseExemplar(const std::vector<GraspRecord>& grasps, const CategoryRule& rule,
                              const ExemplarObject& object) {
  if (grasps.empty()) throw WorkError("the grasp file holds no grasps");
  if (rule.rule == "max_quality") return MaxQuality(grasps);
  constexpr double kDeg = M_PI / 180.0;
  ExemplarChoice best;
  best.rule = rule.rule;
  bool found = false;
  if (rule.rule == "box") {
    if (!object.known) throw UsageError("the box rule needs the object's bounds: pass --mesh");
    const Eigen::Vector3d ext = object.bounds.sizes();
    const Eigen::Vector3d thin = ext.x() <= ext.y() ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector2d axis = object.bounds.center().head<2>();
    double best_d = std::numeric_limits<double>::infinity();
    std::vector<std::pair<size_t, double>> passing;
    for (size_t i = 0; i < grasps.size(); ++i) {
      const Eigen::Matrix3d R = grasps[i].T_obj_grasp.linear();
      const double approach = std::acos(std::clamp(-R.col(2).z(), -1.0, 1.0));
      const double closing = std::acos(std::clamp(std::abs(R.col(1).dot(thin)), 0.0, 1.0));
      if (approach > rule.max_approach_deg * kDeg || closing > rule.closing_tolerance_deg * kDeg) continue;
      const double d = (grasps[i].T_obj_grasp.translation().head<2>() - axis).norm();
      passing.push_back({i, d});
      best_d = std::min(best_d, d);
    }
    for (const auto& [i, d] : passing) {
      if (d > best_d + rule.tie_m) continue;
      if (!found || RobustEps(grasps[i]) > RobustEps(grasps[best.index])) {
        best.index = i;
        best.cost = d;
        found = true;
      }
    }
    if (found) {
      const Eigen::Matrix3d R = grasps[best.index].T_obj_grasp.linear();
      best.details = {{"axis_distance_m", best.cost},
                      {"approach_deg", std::acos(std::clamp(-R.col(2).z(), -1.0, 1.0)) / kDeg},
                      {"closing_deg", std::acos(std::clamp(std::abs(R.col(1).dot(thin)), 0.0, 1.0)) / kDeg},
                      {"thin_axis", ext.x() <= ext.y() ? "x" : "y"},
                      {"candidates", passing.size()}};
    }
  } else {  // side_point
    for (size_t i = 0; i < grasps.size(); ++i) {
      const Eigen::Vector3d t = grasps[i].T_obj_grasp.translation();
      const Eigen::Vector3d z = grasps[i].T_obj_grasp.linear().col(2);
      for (size_t k = 0; k + 2 < rule.targets_m.size(); k += 3) {
        const Eigen::Vector3d p(rule.targets_m[k], rule.targets_m[k + 1], rule.targets_m[k + 2]);
        const Eigen::Vector3d a =
            Eigen::Vector3d(rule.approaches[k], rule.approaches[k + 1], rule.approaches[k + 2]).normalized();
        const double dist = (t - p).norm();
        const double ang = std::acos(std::clamp(z.dot(a), -1.0, 1.0)) / kDeg;
        const double cost = dist / rule.position_scale_m + ang / rule.angle_scale_deg;
        if (!found || cost < best.cost) {
          found = true;
          best.index = i;
          best.cost = cost;
          best.details = {{"target", k / 3}, {"distance_m", dist}, {"approach_angle_deg", ang}};
        }
      }
    }
  }
  if (!found) {
    if (rule.fallback == "max_quality") {
      ExemplarChoice c = MaxQuality(grasps);
      c.fallback = true;
      return c;
    }
    throw WorkError("no grasp satisfies the " + rule.rule + " rule (approach within " +
                    std::to_string(rule.max_approach_deg) + " deg of -z, closing across the thinner side)");
  }
  best.details["robust_epsilon"] = RobustEps(grasps[best.index]);
  best.details["epsilon"] = Eps(grasps[best.index]);
  return best;
}

}  // namespace gf

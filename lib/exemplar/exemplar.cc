#include "exemplar/exemplar.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/config_files.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace gf {

void CategoryRule::Serialize(OptionsVisitor* v) {
  v->VisitEnum("rule", &rule, "how the grasp is chosen", kExemplarRuleNames);
  v->Visit("max_approach_deg", &max_approach_deg, "box: approach within this of -z of the object (deg)", InRangeAbove(0, 180));
  v->Visit("closing_tolerance_deg", &closing_tolerance_deg,
           "box: closing axis within this of the thinner horizontal side (deg)", InRangeAbove(0, 90));
  v->Visit("tie_m", &tie_m, "box: axis distances within this of the best tie; robust epsilon decides (m)", AtLeast(0));
  v->Visit("targets_m", &targets_m, "side_point: points [x, y, z, ...] in targets_frame", Finite());
  v->Visit("approaches", &approaches, "side_point: approach direction per point [ax, ay, az, ...]", Finite());
  v->Visit("closings", &closings, "side_point: closing axis per point [cx, cy, cz, ...], sign ignored; empty = not scored",
           Finite());
  v->VisitEnum("targets_frame", &targets_frame,
               "side_point: targets_m in object-frame metres (object) or -1..1 across the bounding box (extent)",
               kTargetsFrameNames);
  v->VisitEnum("anchor", &anchor, "side_point: a target found from the geometry instead of targets_m", kRuleAnchorNames);
  v->Visit("rim_depth_m", &rim_depth_m, "rim_opposite_handle: tool point this far below the rim's top (m)",
           InRangeBelow(0, 0.05));
  v->Visit("position_scale_m", &position_scale_m, "side_point: metres worth one unit of cost", Above(0));
  v->Visit("angle_scale_deg", &angle_scale_deg, "side_point: degrees worth one unit of cost", Above(0));
  v->Visit("region_m", &region_m, "side_point: a target's region: the tool point within this of it (m)", Above(0));
  v->Visit("region_deg", &region_deg, "side_point: ... and the approach (and closing) within this (deg)",
           InRangeAbove(0, 180));
  v->VisitEnum("fallback", &fallback, "when no grasp passes: \"\" (error) or max_quality", kExemplarFallbackNames);
}

std::string CategoryRule::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (targets_m.size() % 3 != 0) return "targets_m must hold 3 numbers per point";
  if (approaches.size() != targets_m.size()) return "approaches must hold one direction (3 numbers) per target";
  for (size_t i = 0; i + 2 < approaches.size(); i += 3)
    if (Eigen::Vector3d(approaches[i], approaches[i + 1], approaches[i + 2]).norm() < 1e-9)
      return "approaches must be non-zero directions";
  if (!closings.empty() && closings.size() != targets_m.size())
    return "closings must be empty or hold one axis (3 numbers) per target";
  for (size_t i = 0; i + 2 < closings.size(); i += 3)
    if (Eigen::Vector3d(closings[i], closings[i + 1], closings[i + 2]).norm() < 1e-9)
      return "closings must be non-zero directions";
  if (anchor != RuleAnchor::kNone && !targets_m.empty()) return "give targets_m or an anchor, not both";
  if (rule == ExemplarRule::kSidePoint && targets_m.empty() && anchor == RuleAnchor::kNone)
    return "side_point needs at least one target (targets_m) or an anchor";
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
    // A bare rule name: only the rules that need no settings (side_point needs its targets).
    const auto rule = ParseEnum(kExemplarRuleNames, name);
    if (!rule || *rule == ExemplarRule::kSidePoint)
      throw UsageError("unknown category '" + name + "' (no " +
                       ConfigFilePath("categories", name).string() +
                       ", and not the rule box or max_quality)");
    r.rule = *rule;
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

namespace {

constexpr double kDeg = M_PI / 180.0;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}

double Percentile(std::vector<double> v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// A cup-like object's rim and handle, from its vertices (object frame, z up): the rim is the ring of
// vertices within a few millimetres of the top; its centre the middle of their extent once points
// far outside the ring (a handle reaching the top) are dropped. The handle is what lies well outside
// the rim's outer radius below it, and its direction the mean of those points about the centre.
RuleTarget RimOppositeHandle(const Eigen::MatrixX3d& V, double rim_depth_m) {
  const double z_top = V.col(2).maxCoeff(), z_bottom = V.col(2).minCoeff(), height = z_top - z_bottom;
  const double band = std::max(0.002, 0.02 * height);
  std::vector<Eigen::Vector2d> ring;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (V(i, 2) > z_top - band) ring.emplace_back(V(i, 0), V(i, 1));
  if (ring.size() < 8) throw WorkError("rim_opposite_handle: no rim found (too few vertices at the top)");
  auto centre_of = [](const std::vector<Eigen::Vector2d>& pts) {
    Eigen::AlignedBox2d box;
    for (const auto& p : pts) box.extend(p);
    return Eigen::Vector2d(box.center());
  };
  Eigen::Vector2d centre = centre_of(ring);
  std::vector<double> radii;
  for (const auto& p : ring) radii.push_back((p - centre).norm());
  const double typical = Percentile(radii, 0.5);
  std::vector<Eigen::Vector2d> kept;
  for (const auto& p : ring)
    if ((p - centre).norm() < 1.5 * typical) kept.push_back(p);
  centre = centre_of(kept);
  radii.clear();
  for (const auto& p : kept) radii.push_back((p - centre).norm());
  const double r_outer = Percentile(radii, 0.98), r_inner = Percentile(radii, 0.02);

  const double outside = r_outer + std::max(0.003, 0.05 * r_outer);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  size_t handle_points = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    if (V(i, 2) < z_bottom + 0.1 * height || V(i, 2) > z_top - band) continue;
    const Eigen::Vector2d d = Eigen::Vector2d(V(i, 0), V(i, 1)) - centre;
    if (d.norm() > outside) {
      sum += d.normalized();
      ++handle_points;
    }
  }
  if (handle_points < 8 || sum.norm() < 1e-9)
    throw WorkError("rim_opposite_handle: no handle found outside the rim (" + std::to_string(handle_points) +
                    " points beyond " + std::to_string(outside * 1000).substr(0, 5) + " mm)");
  const Eigen::Vector2d handle = sum.normalized();
  const double r_wall = 0.5 * (r_inner + r_outer);
  RuleTarget t;
  t.region = "rim opposite the handle";
  const Eigen::Vector2d p = centre - r_wall * handle;
  t.point_obj = Eigen::Vector3d(p.x(), p.y(), z_top - rim_depth_m);
  t.approach_obj = -Eigen::Vector3d::UnitZ();
  t.closing_obj = Eigen::Vector3d(handle.x(), handle.y(), 0);
  t.found = {{"rim_centre_m", {centre.x(), centre.y()}},
             {"rim_radius_m", {r_inner, r_outer}},
             {"rim_top_m", z_top},
             {"handle_azimuth_deg", std::atan2(handle.y(), handle.x()) / kDeg},
             {"handle_points", handle_points}};
  return t;
}

Eigen::Vector3d Triple(const std::vector<double>& v, size_t k) { return {v[k], v[k + 1], v[k + 2]}; }

Eigen::Vector3d BoxThinAxis(const ExemplarObject& object) {
  const Eigen::Vector3d ext = object.bounds.sizes();
  return ext.x() <= ext.y() ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
}
double BoxApproachDeg(const Eigen::Matrix3d& R) { return AngleDeg(R.col(2), -Eigen::Vector3d::UnitZ()); }
double BoxClosingDeg(const Eigen::Matrix3d& R, const ExemplarObject& object) {
  return std::acos(std::clamp(std::abs(R.col(1).dot(BoxThinAxis(object))), 0.0, 1.0)) / kDeg;
}
// The box rule's filters: approach from above, closing across the thinner side.
bool PassesBoxFilters(const Eigen::Isometry3d& T_obj_grasp, const CategoryRule& rule, const ExemplarObject& object) {
  const Eigen::Matrix3d R = T_obj_grasp.linear();
  return BoxApproachDeg(R) <= rule.max_approach_deg && BoxClosingDeg(R, object) <= rule.closing_tolerance_deg;
}

// The best grasp among those that pass the box rule's filters (approach from above, closing across
// the thinner side), by distance of the tool point to the vertical axis through the top's centre.
bool ChooseBox(const std::vector<GraspRecord>& grasps, const CategoryRule& rule, const ExemplarObject& object,
               ExemplarChoice* best) {
  if (!object.known) throw UsageError("the box rule needs the object's bounds: pass --mesh");
  const Eigen::Vector3d ext = object.bounds.sizes();
  const Eigen::Vector2d axis = object.bounds.center().head<2>();
  double best_d = std::numeric_limits<double>::infinity();
  std::vector<std::pair<size_t, double>> passing;
  for (size_t i = 0; i < grasps.size(); ++i) {
    if (!PassesBoxFilters(grasps[i].T_obj_grasp, rule, object)) continue;
    const double d = (grasps[i].T_obj_grasp.translation().head<2>() - axis).norm();
    passing.push_back({i, d});
    best_d = std::min(best_d, d);
  }
  bool found = false;
  for (const auto& [i, d] : passing) {
    if (d > best_d + rule.tie_m) continue;
    if (!found || RobustEps(grasps[i]) > RobustEps(grasps[best->index])) {
      best->index = i;
      best->cost = d;
      found = true;
    }
  }
  if (!found) return false;
  const Eigen::Matrix3d R = grasps[best->index].T_obj_grasp.linear();
  best->details = {{"region", "top centre, across the thinner side"},
                   {"axis_distance_m", best->cost},
                   {"approach_deg", BoxApproachDeg(R)},
                   {"closing_deg", BoxClosingDeg(R, object)},
                   {"thin_axis", ext.x() <= ext.y() ? "x" : "y"},
                   {"candidates", passing.size()}};
  return true;
}

// The grasp of least cost to any target, among those in a target's region when any is (a grasp just
// outside the region must not win over one inside it by cost); the details say which region it chose,
// whether the grasp lies in it, and by how much it missed the target (distance, approach and closing
// angles).
bool ChooseNearestTarget(const std::vector<GraspRecord>& grasps, const CategoryRule& rule,
                         const std::vector<RuleTarget>& targets, ExemplarChoice* best) {
  bool found = false, best_in_region = false;
  for (size_t i = 0; i < grasps.size(); ++i) {
    for (size_t k = 0; k < targets.size(); ++k) {
      const RuleTarget& target = targets[k];
      const TargetMiss miss = MeasureTargetMiss(ToGraspTarget(target, rule), grasps[i].T_obj_grasp);
      const double cost = miss.distance_m / rule.position_scale_m + (miss.approach_deg + miss.closing_deg) / rule.angle_scale_deg;
      if (found && (miss.in_region != best_in_region ? best_in_region : !(cost < best->cost))) continue;
      best_in_region = miss.in_region;
      found = true;
      best->index = i;
      best->cost = cost;
      best->details = {{"target", k},
                       {"region", target.region},
                       {"target_m", {target.point_obj.x(), target.point_obj.y(), target.point_obj.z()}},
                       {"distance_m", miss.distance_m},
                       {"approach_angle_deg", miss.approach_deg}};
      if (target.closing_obj) best->details["closing_angle_deg"] = miss.closing_deg;
      best->details["in_region"] = miss.in_region;
      if (!target.found.empty()) best->details["found"] = target.found;
    }
  }
  return found;
}

}  // namespace

GraspTarget ToGraspTarget(const RuleTarget& target, const CategoryRule& rule) {
  GraspTarget t;
  t.point_obj = target.point_obj;
  t.approach_obj = target.approach_obj.normalized();
  if (target.closing_obj) t.closing_obj = target.closing_obj->normalized();
  t.radius_m = rule.region_m;
  t.angle_deg = rule.region_deg;
  return t;
}

std::vector<RuleTarget> ResolveTargets(const CategoryRule& rule, const ExemplarObject& object) {
  if (rule.anchor == RuleAnchor::kRimOppositeHandle) {
    if (object.vertices.rows() == 0)
      throw UsageError("the rim_opposite_handle anchor finds the rim and handle on the mesh: pass --mesh");
    return {RimOppositeHandle(object.vertices, rule.rim_depth_m)};
  }
  if (rule.targets_frame == TargetsFrame::kExtent && !object.known)
    throw UsageError("targets_frame extent needs the object's bounds: pass --mesh");
  std::vector<RuleTarget> targets;
  for (size_t k = 0; k + 2 < rule.targets_m.size(); k += 3) {
    RuleTarget t;
    t.region = "target " + std::to_string(k / 3);
    t.point_obj = Triple(rule.targets_m, k);
    if (rule.targets_frame == TargetsFrame::kExtent)
      t.point_obj = object.bounds.center() + 0.5 * object.bounds.sizes().cwiseProduct(t.point_obj);
    t.approach_obj = Triple(rule.approaches, k).normalized();
    if (!rule.closings.empty()) t.closing_obj = Triple(rule.closings, k).normalized();
    targets.push_back(std::move(t));
  }
  return targets;
}

std::vector<RuleRegion> RuleRegions(const CategoryRule& rule, const ExemplarObject& object,
                                    const std::vector<Eigen::Isometry3d>& T_obj_grasps) {
  std::vector<RuleRegion> regions;
  if (rule.rule != ExemplarRule::kSidePoint) return regions;
  for (RuleTarget& t : ResolveTargets(rule, object)) {
    RuleRegion r;
    r.region = ToGraspTarget(t, rule);
    for (const Eigen::Isometry3d& T_obj_grasp : T_obj_grasps)
      r.grasps_in_region += MeasureTargetMiss(r.region, T_obj_grasp).in_region;
    r.target = std::move(t);
    regions.push_back(std::move(r));
  }
  return regions;
}

namespace {

ExemplarChoice ChooseByRule(const std::vector<GraspRecord>& grasps, const CategoryRule& rule,
                            const ExemplarObject& object) {
  if (grasps.empty()) throw WorkError("the grasp file holds no grasps");
  if (rule.rule == ExemplarRule::kMaxQuality) return MaxQuality(grasps);
  ExemplarChoice best;
  best.rule = NameOf(kExemplarRuleNames, rule.rule);
  const bool found = rule.rule == ExemplarRule::kBox
                         ? ChooseBox(grasps, rule, object, &best)
                         : ChooseNearestTarget(grasps, rule, ResolveTargets(rule, object), &best);
  if (!found) {
    if (rule.fallback == ExemplarFallback::kMaxQuality) {
      ExemplarChoice c = MaxQuality(grasps);
      c.fallback = true;
      return c;
    }
    throw WorkError("no grasp satisfies the " + best.rule + " rule (approach within " +
                    std::to_string(rule.max_approach_deg) + " deg of -z, closing across the thinner side)");
  }
  best.details["robust_epsilon"] = RobustEps(grasps[best.index]);
  best.details["epsilon"] = Eps(grasps[best.index]);
  return best;
}


// Whether a grasp is one the rule would consider before ranking: in a target's region (side_point) or
// through the filters (box); max_quality considers every grasp.
bool RuleCandidate(const GraspRecord& g, const CategoryRule& rule, const ExemplarObject& object,
                   const std::vector<RuleTarget>& targets) {
  if (rule.rule == ExemplarRule::kBox) return PassesBoxFilters(g.T_obj_grasp, rule, object);
  if (rule.rule == ExemplarRule::kMaxQuality) return true;
  for (const RuleTarget& t : targets)
    if (MeasureTargetMiss(ToGraspTarget(t, rule), g.T_obj_grasp).in_region) return true;
  return false;
}

}  // namespace

ExemplarChoice ChooseExemplar(const std::vector<GraspRecord>& grasps, const CategoryRule& rule,
                              const ExemplarObject& object, const std::vector<bool>& lifted) {
  if (lifted.empty()) return ChooseByRule(grasps, rule, object);
  if (lifted.size() != grasps.size())
    throw ValueError("physics results: " + std::to_string(lifted.size()) + " for " + std::to_string(grasps.size()) +
                     " grasps");
  // The rule among the grasps that lifted, its index mapped back into the whole list.
  std::vector<GraspRecord> kept;
  std::vector<size_t> kept_index;
  for (size_t i = 0; i < grasps.size(); ++i)
    if (lifted[i]) {
      kept.push_back(grasps[i]);
      kept_index.push_back(i);
    }
  if (kept.empty())
    throw ValueError("none of the " + std::to_string(grasps.size()) + " grasps lifted in physics");
  if (rule.rule == ExemplarRule::kBox && !object.known)
    throw UsageError("the box rule needs the object's bounds: pass --mesh");
  const std::vector<RuleTarget> targets =
      rule.rule == ExemplarRule::kSidePoint ? ResolveTargets(rule, object) : std::vector<RuleTarget>{};
  size_t dropped_candidates = 0;
  for (size_t i = 0; i < grasps.size(); ++i)
    dropped_candidates += !lifted[i] && RuleCandidate(grasps[i], rule, object, targets);
  ExemplarChoice choice = ChooseByRule(kept, rule, object);
  choice.index = kept_index[choice.index];
  choice.details["physics"] = {{"lifted", kept.size()},
                               {"dropped_not_lifted", grasps.size() - kept.size()},
                               {"dropped_rule_candidates", dropped_candidates}};
  return choice;
}

}  // namespace gf

// Whether an object's exemplar lands where its category intends, judged from the object's own
// geometry (the parameters it was made from), not from the rule's targets: a mug's rim within 20 deg
// of the side opposite its handle at the rim's height, a shoe's collar on the left of the mouth, a
// box's top centre across its thinner side (issue 15). And the exemplar stage's choice on an object
// as the recipes make it: planned grasps, the rule's target regions planned where they hold none
// (grasps --category), then the rule. Header-only, as fast_plan_options.h: the tests and benchmarks
// that use it link gf_grasps, gf_exemplar and gf_objects themselves.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "exemplar/exemplar.h"
#include "grasps/grasps.h"
#include "gripper/gripper.h"
#include "objects/objects.h"

namespace gf::testing {

inline double ApproachFromAboveDeg(const Eigen::Isometry3d& T_obj_grasp) {
  return std::acos(std::clamp(-T_obj_grasp.linear().col(2).z(), -1.0, 1.0)) * 180 / M_PI;
}

/// Angle (deg) between the closing axis and `axis`, sign ignored.
inline double ClosingOffDeg(const Eigen::Isometry3d& T_obj_grasp, const Eigen::Vector3d& axis) {
  return std::acos(std::min(1.0, std::abs(T_obj_grasp.linear().col(1).dot(axis.normalized())))) * 180 / M_PI;
}

/// A box from above, across its thinner side, near the vertical axis through the top's centre; ""
/// when it is, else why not.
inline std::string BoxMiss(const GeneratedObject& o, const Eigen::Isometry3d& T_obj_grasp) {
  const Eigen::AlignedBox3d b = o.mesh.Bounds();
  const Eigen::Vector3d thin = b.sizes().x() <= b.sizes().y() ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  if (ApproachFromAboveDeg(T_obj_grasp) > 15) return "not from above";
  if (ClosingOffDeg(T_obj_grasp, thin) > 15) return "not across the thin side";
  if ((T_obj_grasp.translation().head<2>() - b.center().head<2>()).norm() > 0.01) return "off the top's centre";
  return "";
}

/// A mug (lib/objects' MakeMug: axis on z, rim at height_m, handle at handle_azimuth_deg) by the rim
/// within 20 deg of the side opposite the handle, the tool point on the wall at the rim's height,
/// from above.
inline std::string MugRimMiss(const GeneratedObject& o, const Eigen::Isometry3d& T_obj_grasp) {
  const auto& p = o.parameters;
  const double R = p.at("outer_radius_m"), wall = p.at("wall_m"), height = p.at("height_m");
  const Eigen::Vector3d t = T_obj_grasp.translation();
  const double opposite = p.at("handle_azimuth_deg") + 180;
  const double round_deg = std::abs(std::remainder(std::atan2(t.y(), t.x()) * 180 / M_PI - opposite, 360.0));
  if (round_deg > 20) return std::to_string(int(std::lround(round_deg))) + " deg round from the side opposite the handle";
  const double r = std::hypot(t.x(), t.y());
  if (r < R - wall - 0.005 || r > R + 0.005) return "off the wall (" + std::to_string(int(std::lround(r * 1000))) + " mm from the axis)";
  if (t.z() < height - 0.02 || t.z() > height + 0.003) return "not at the rim's height";
  if (ApproachFromAboveDeg(T_obj_grasp) > 30) return "not from above";
  return "";
}

/// A shoe (lib/objects' MakeShoe: toe on +x, mouth at the rear) on the collar left of the mouth: the
/// tool point beside the mouth along x, on the +y side of the upper, near the collar's top, from
/// above, closing across the wall.
inline std::string ShoeCollarMiss(const GeneratedObject& o, const Eigen::Isometry3d& T_obj_grasp) {
  const auto& p = o.parameters;
  const double L = p.at("length_m"), W = p.at("width_m"), hh = p.at("heel_height_m"), th = p.at("toe_height_m");
  const double wall = p.at("wall_m"), ml = p.at("mouth_length_m");
  const double mouth_cx = -0.5 * L + 2 * wall + 0.003 + 0.5 * ml;  // as MakeShoe
  const Eigen::Vector3d t = T_obj_grasp.translation();
  if (std::abs(t.x() - mouth_cx) > 0.5 * ml) return "not beside the mouth";
  if (t.y() < 0.25 * W || t.y() > 0.5 * W + 0.005) return "not on the left of the mouth";
  const double top = hh + (th - hh) * std::clamp((t.x() + 0.5 * L) / L, 0.0, 1.0);
  if (t.z() < top - 0.03 || t.z() > top + 0.005) return "not at the collar's height";
  if (ApproachFromAboveDeg(T_obj_grasp) > 30) return "not from above";
  if (ClosingOffDeg(T_obj_grasp, Eigen::Vector3d::UnitY()) > 30) return "not across the wall";
  return "";
}

/// The judge of the object's family ("" = in the intended region).
inline std::string IntendedRegionMiss(const GeneratedObject& o, const Eigen::Isometry3d& T_obj_grasp) {
  if (o.family == "mug") return MugRimMiss(o, T_obj_grasp);
  if (o.family == "shoe") return ShoeCollarMiss(o, T_obj_grasp);
  return BoxMiss(o, T_obj_grasp);
}

struct ExemplarOnObject {
  std::string region;  ///< the region the rule chose ("-" for the box rule)
  std::string miss;    ///< "" in the intended region, else why not
  double distance_m = std::numeric_limits<double>::quiet_NaN();  ///< side_point: from the target
  bool rule_in_region = false;  ///< side_point: the rule's own figure
  size_t seeded = 0;            ///< grasps planned in the rule's regions
  bool chose_seeded = false;
};

/// The exemplar on `o` as the recipe chooses it: PlanGrasps with `options`, what `grasps --category`
/// adds (PlanGraspsNearTargets in each of the rule's regions that holds no planned grasp), then
/// ChooseExemplar with the object's category rule, judged by IntendedRegionMiss. *planned_only (when
/// given): the choice among the planned grasps alone, as before target-seeded planning.
inline ExemplarOnObject ChooseExemplarOn(const GeneratedObject& o, const GripperModel& gripper,
                                         const GraspPlanOptions& options, uint64_t seed, int threads,
                                         ExemplarOnObject* planned_only = nullptr) {
  const CategoryRule rule = LoadCategoryRule(o.category);
  GraspPlanResult plan = PlanGrasps(o.mesh, gripper, options, seed, threads);
  ExemplarObject object;
  object.bounds = o.mesh.Bounds();
  object.known = true;
  object.vertices = o.mesh.V;
  auto choose = [&](const GraspPlanResult& grasps, size_t planned) {
    ExemplarOnObject r;
    r.seeded = grasps.grasps.size() - planned;
    const GraspFile file = ToGraspFile(grasps, gripper.name, o.name);
    const ExemplarChoice choice = ChooseExemplar(file.grasps, rule, object);
    r.region = choice.details.value("region", std::string("-"));
    r.distance_m = choice.details.value("distance_m", std::numeric_limits<double>::quiet_NaN());
    r.rule_in_region = choice.details.value("in_region", false);
    r.chose_seeded = choice.index >= planned;
    r.miss = choice.fallback ? "fell back to max_quality" : IntendedRegionMiss(o, file.grasps[choice.index].T_obj_grasp);
    return r;
  };
  const size_t planned = plan.grasps.size();
  if (planned_only) *planned_only = choose(plan, planned);
  std::vector<Eigen::Isometry3d> poses;
  for (const GraspCandidate& g : plan.grasps) poses.push_back(g.T_obj_grasp);
  std::vector<GraspTarget> missed;
  for (const RuleRegion& region : RuleRegions(rule, object, poses))
    if (region.grasps_in_region == 0) missed.push_back(region.region);
  if (!missed.empty())
    for (GraspCandidate& g : PlanGraspsNearTargets(o.mesh, gripper, options, missed, seed, threads).grasps)
      plan.grasps.push_back(std::move(g));
  return choose(plan, planned);
}

}  // namespace gf::testing

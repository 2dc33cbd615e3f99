// One exemplar grasp per object, chosen from grasps.json by the object's category rule
// (configs/categories/<category>.yaml), as the paper labels each object with one grasp.
//
// Rules:
//  - "box": top-down toward the object centre (the paper's boxes): approach within max_approach_deg
//    of -z_obj, jaws closing within closing_tolerance_deg of the thinner horizontal side of the
//    object's bounding box, and the tool point nearest the vertical axis through the top face's
//    centre; ties (within tie_m) go to the higher robust epsilon.
//  - "side_point": the grasp nearest one of `targets_m` and its approach direction: cost
//    |t - p| / position_scale_m + angle(z, a) / angle_scale_deg (+ angle(y, closing) / angle_scale_deg
//    where the rule gives closing axes). Targets are stated in the object's own terms, so that one
//    rule fits every instance of a category: in metres (targets_frame object), normalised to the
//    object's bounding box (extent: -1..1 per axis; the paper's shoes, grasped on the left of the
//    mouth), or found from the geometry (anchor rim_opposite_handle: a mug's rim on the side opposite
//    its handle, wherever the handle is).
//  - "max_quality": the highest robust epsilon, then epsilon.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/options.h"
#include "grasps/grasp_target.h"
#include "io/grasp_file.h"

namespace gf {

/// The rules above, by their names in category files.
enum class ExemplarRule { kMaxQuality, kBox, kSidePoint };
inline constexpr EnumNames<ExemplarRule, 3> kExemplarRuleNames{{{ExemplarRule::kMaxQuality, "max_quality"},
                                                                {ExemplarRule::kBox, "box"},
                                                                {ExemplarRule::kSidePoint, "side_point"}}};
/// How side_point targets are stated: object-frame metres, or -1..1 across the object's bounding box.
enum class TargetsFrame { kObject, kExtent };
inline constexpr EnumNames<TargetsFrame, 2> kTargetsFrameNames{
    {{TargetsFrame::kObject, "object"}, {TargetsFrame::kExtent, "extent"}}};
/// A target found from the object's geometry instead of targets_m (written "" for none).
enum class RuleAnchor { kNone, kRimOppositeHandle };
inline constexpr EnumNames<RuleAnchor, 2> kRuleAnchorNames{
    {{RuleAnchor::kNone, ""}, {RuleAnchor::kRimOppositeHandle, "rim_opposite_handle"}}};
/// What a rule does when no grasp passes its filters: fail (written "") or take the best by quality.
enum class ExemplarFallback { kNone, kMaxQuality };
inline constexpr EnumNames<ExemplarFallback, 2> kExemplarFallbackNames{
    {{ExemplarFallback::kNone, ""}, {ExemplarFallback::kMaxQuality, "max_quality"}}};

struct CategoryRule {
  ExemplarRule rule = ExemplarRule::kMaxQuality;
  double max_approach_deg = 20;       ///< box: approach within this of -z_obj
  double closing_tolerance_deg = 20;  ///< box: closing axis within this of the thinner horizontal side
  double tie_m = 0.001;               ///< box: grasps this close to the best distance tie
  std::vector<double> targets_m;      ///< side_point: points, 3 numbers each, in targets_frame
  std::vector<double> approaches;     ///< side_point: an approach direction per point, 3 numbers each
  /// side_point: a closing axis per point (3 numbers each, sign ignored); empty = closing not scored.
  std::vector<double> closings;
  TargetsFrame targets_frame = TargetsFrame::kObject;  ///< side_point: how targets_m is stated
  /// side_point: a target from the geometry instead of targets_m. rim_opposite_handle: on the rim's
  /// wall, rim_depth_m below its top, on the side opposite the handle, approached from above and
  /// closing across the wall.
  RuleAnchor anchor = RuleAnchor::kNone;
  double rim_depth_m = 0.005;         ///< rim_opposite_handle: tool point below the rim's top (m)
  double position_scale_m = 0.01;     ///< side_point: metres worth one unit of cost
  double angle_scale_deg = 30;        ///< side_point: degrees worth one unit of cost
  /// side_point: the region each target stands for: the tool point within region_m of it, approach
  /// (and closing) within region_deg. The exemplar's figures say whether its choice lies there; where
  /// no planned grasp does, `grasps --category` plans in the region itself (PlanGraspsNearTargets).
  double region_m = 0.01;
  double region_deg = 20;
  /// When no grasp passes the rule's filters: kNone (an error) or kMaxQuality.
  ExemplarFallback fallback = ExemplarFallback::kNone;

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

/// A category file by name (configs/categories/<name>.yaml), by path, or one of the rule names with
/// default settings. @throws InputError for a bad file, UsageError for an unknown name.
CategoryRule LoadCategoryRule(const std::string& name_or_path, std::filesystem::path* file_used = nullptr);

/// Object geometry the rules need (from grasps.json "object_info" or from the mesh).
struct ExemplarObject {
  Eigen::AlignedBox3d bounds;
  bool known = false;
  Eigen::MatrixX3d vertices;  ///< object frame; anchors need them (from --mesh), empty otherwise
};

/// One side_point target in the object frame, with the region it stands for.
struct RuleTarget {
  std::string region;         ///< "target 0", ..., or the anchor's region ("rim opposite the handle")
  Eigen::Vector3d point_obj;  ///< where the tool point should be
  Eigen::Vector3d approach_obj;
  std::optional<Eigen::Vector3d> closing_obj;  ///< closing axis, sign ignored
  nlohmann::json found = nlohmann::json::object();  ///< what the anchor measured (handle azimuth, rim radius)
};

/// A target with the rule's region about it, as the planner and the figures judge it.
GraspTarget ToGraspTarget(const RuleTarget& target, const CategoryRule& rule);

/// The rule's targets for this object: targets_m as stated (scaled by the bounds for extent), or the
/// anchor found on `object.vertices`. @throws UsageError when the rule needs bounds or vertices that
/// `object` lacks, WorkError when the anchor is not found (a mug without a handle).
std::vector<RuleTarget> ResolveTargets(const CategoryRule& rule, const ExemplarObject& object);

/// A target of the rule with its region, and how many of the grasps given lie there.
struct RuleRegion {
  RuleTarget target;
  GraspTarget region;
  size_t grasps_in_region = 0;
};

/// The regions where the rule wants its grasp on this object, each with the count of `T_obj_grasps`
/// in it: what `grasps --category` checks the planned grasps against, planning in a region that holds
/// none (PlanGraspsNearTargets). side_point rules only (empty for the others: the box rule's filters
/// pick among the grasps along the object's axes, which the planner always samples).
/// @throws as ResolveTargets.
std::vector<RuleRegion> RuleRegions(const CategoryRule& rule, const ExemplarObject& object,
                                    const std::vector<Eigen::Isometry3d>& T_obj_grasps);

struct ExemplarChoice {
  size_t index = 0;      ///< into the grasp list
  std::string rule;      ///< the rule that chose it ("box", or "max_quality" as a fallback)
  bool fallback = false;
  double cost = 0;       ///< the rule's figure for it (box: axis distance m; side_point: cost)
  nlohmann::json details = nlohmann::json::object();  ///< the rule's figures (axis distance, angles...)
};

/// `lifted`: empty, or one flag per grasp (sim.json's results): the rule then chooses only among the
/// grasps that lifted in physics, as a grasp that slips gives labels that slip however well it meets
/// the rule, and `details["physics"]` says how many were dropped (in all, and among those in the
/// rule's region or passing its filters).
/// @throws WorkError when no grasp passes the rule and there is no fallback; UsageError when the rule
/// needs the object's bounds and none are known; ValueError when `lifted` does not hold one flag per
/// grasp or holds none set.
ExemplarChoice ChooseExemplar(const std::vector<GraspRecord>& grasps, const CategoryRule& rule,
                              const ExemplarObject& object, const std::vector<bool>& lifted = {});


/// Bounds from a grasps.json's "object_info", if present.
ExemplarObject ExemplarObjectFromGraspFile(const GraspFile& file);

}  // namespace gf

// One exemplar grasp per object, chosen from grasps.json by the object's category rule
// (configs/categories/<category>.yaml), as the paper labels each object with one grasp.
//
// Rules:
//  - "box": top-down toward the object centre (the paper's boxes): approach within max_approach_deg
//    of -z_obj, jaws closing within closing_tolerance_deg of the thinner horizontal side of the
//    object's bounding box, and the tool point nearest the vertical axis through the top face's
//    centre; ties (within tie_m) go to the higher robust epsilon.
//  - "side_point": the grasp nearest one of `targets_m` (object-frame points) and its approach
//    direction: cost |t - p| / position_scale_m + angle(z, a) / angle_scale_deg (the paper's shoes,
//    grasped on the left of the mouth; mugs by the rim or the handle).
//  - "max_quality": the highest robust epsilon, then epsilon.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "core/options.h"
#include "io/grasp_file.h"

namespace gf {

struct CategoryRule {
  std::string rule = "max_quality";  ///< "box", "side_point" or "max_quality"
  double max_approach_deg = 20;       ///< box: approach within this of -z_obj
  double closing_tolerance_deg = 20;  ///< box: closing axis within this of the thinner horizontal side
  double tie_m = 0.001;               ///< box: grasps this close to the best distance tie
  std::vector<double> targets_m;      ///< side_point: object-frame points, 3 numbers each
  std::vector<double> approaches;     ///< side_point: an approach direction per point, 3 numbers each
  double position_scale_m = 0.01;     ///< side_point: metres worth one unit of cost
  double angle_scale_deg = 30;        ///< side_point: degrees worth one unit of cost
  /// When no grasp passes the rule's filters: "" (an error) or "max_quality".
  std::string fallback;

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
};

struct ExemplarChoice {
  size_t index = 0;      ///< into the grasp list
  std::string rule;      ///< the rule that chose it ("box", or "max_quality" as a fallback)
  bool fallback = false;
  double cost = 0;       ///< the rule's figure for it (box: axis distance m; side_point: cost)
  nlohmann::json details = nlohmann::json::object();  ///< the rule's figures (axis distance, angles...)
};

/// @throws WorkError when no grasp passes the rule and there is no fallback; UsageError when the rule
/// needs the object's bounds and none are known.
ExemplarChoice ChooseExemplar(const std::vector<GraspRecord>& grasps, const CategoryRule& rule,
                              const ExemplarObject& object);

/// Bounds from a grasps.json's "object_info", if present.
ExemplarObject ExemplarObjectFromGraspFile(const GraspFile& file);

}  // namespace gf

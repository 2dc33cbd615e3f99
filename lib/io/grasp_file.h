// grasps.json and exemplar.json (docs/formats.md), shared by grasp planning, physics, exemplar
// selection and labels.
//
// grasps.json: {"gripper": "robotiq_2f85", "object": "cracker", "grasps": [
//   {"T_obj_grasp": 4x4, "width_m": 0.058, "quality": {"force_closure": true, "epsilon": 0.12,
//    "volume": 0.003, "robust_epsilon": 0.1}, "contacts": [...], "found_by": "anneal", ...}, ...]}
// exemplar.json: {"rule": "box", "object": "cracker", "gripper": "robotiq_2f85", "grasp": {one entry}}
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gf {

struct GraspRecord {
  Eigen::Isometry3d T_obj_grasp = Eigen::Isometry3d::Identity();
  double width_m = 0;  ///< distance between the pads at contact
  /// Every other key of the entry (quality, contacts, found_by...), kept verbatim.
  nlohmann::json extra = nlohmann::json::object();
};

struct GraspFile {
  std::string gripper;
  std::string object;
  std::vector<GraspRecord> grasps;
  nlohmann::json extra = nlohmann::json::object();  ///< other top-level keys (settings...)
};

struct ExemplarFile {
  std::string rule;
  std::string object;
  std::string gripper;
  GraspRecord grasp;
  nlohmann::json extra = nlohmann::json::object();
};

nlohmann::json GraspToJson(const GraspRecord& g);
/// @throws ValueError for a missing/non-rigid T_obj_grasp or a bad width.
GraspRecord GraspFromJson(const nlohmann::json& j);

/// @throws InputError naming the file (missing, malformed, a pose that is not rigid, NaN...).
GraspFile ReadGraspFile(const std::filesystem::path& file);
void WriteGraspFile(const std::filesystem::path& file, const GraspFile& grasps);

/// @throws InputError naming the file.
ExemplarFile ReadExemplarFile(const std::filesystem::path& file);
void WriteExemplarFile(const std::filesystem::path& file, const ExemplarFile& exemplar);

}  // namespace gf

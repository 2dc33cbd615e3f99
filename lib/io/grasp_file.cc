#include "io/grasp_file.h"

#include <cmath>

#include "core/error.h"
#include "core/json_io.h"
#include "core/transform.h"

namespace gf {

nlohmann::json GraspToJson(const GraspRecord& g) {
  nlohmann::json j = g.extra;
  j["T_obj_grasp"] = TransformToJson(g.T_obj_grasp);
  j["width_m"] = g.width_m;
  return j;
}

GraspRecord GraspFromJson(const nlohmann::json& j) {
  if (!j.is_object()) throw ValueError("a grasp must be a JSON object");
  GraspRecord g;
  if (!j.contains("T_obj_grasp")) throw ValueError("grasp has no T_obj_grasp");
  try {
    g.T_obj_grasp = TransformFromJson(j["T_obj_grasp"]);
  } catch (const ValueError& e) {
    throw ValueError(std::string("T_obj_grasp: ") + e.what());
  }
  if (j.contains("width_m")) {
    if (!j["width_m"].is_number()) throw ValueError("width_m is not a number");
    g.width_m = j["width_m"].get<double>();
    if (!std::isfinite(g.width_m) || g.width_m < 0) throw ValueError("width_m must be >= 0");
  }
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "T_obj_grasp" && it.key() != "width_m") g.extra[it.key()] = it.value();
  return g;
}

GraspFile ReadGraspFile(const std::filesystem::path& file) {
  const nlohmann::json j = ReadJsonFile(file);
  return WithJsonErrors(file, [&] {
    GraspFile g;
    if (!j.is_object()) throw ValueError("grasps file must be a JSON object");
    g.gripper = j.value("gripper", "");
    g.object = j.value("object", "");
    const auto& list = j.at("grasps");
    if (!list.is_array()) throw ValueError("'grasps' must be a list");
    for (size_t i = 0; i < list.size(); ++i) {
      try {
        g.grasps.push_back(GraspFromJson(list[i]));
      } catch (const ValueError& e) {
        throw ValueError("grasp " + std::to_string(i) + ": " + e.what());
      }
    }
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "gripper" && it.key() != "object" && it.key() != "grasps") g.extra[it.key()] = it.value();
    return g;
  });
}

void WriteGraspFile(const std::filesystem::path& file, const GraspFile& g) {
  nlohmann::json j = g.extra;
  j["gripper"] = g.gripper;
  j["object"] = g.object;
  j["grasps"] = nlohmann::json::array();
  for (const auto& grasp : g.grasps) j["grasps"].push_back(GraspToJson(grasp));
  WriteJsonFile(file, j);
}

ExemplarFile ReadExemplarFile(const std::filesystem::path& file) {
  const nlohmann::json j = ReadJsonFile(file);
  return WithJsonErrors(file, [&] {
    ExemplarFile e;
    if (!j.is_object()) throw ValueError("exemplar file must be a JSON object");
    e.rule = j.at("rule").get<std::string>();
    e.object = j.value("object", "");
    e.gripper = j.value("gripper", "");
    try {
      e.grasp = GraspFromJson(j.at("grasp"));
    } catch (const ValueError& ex) {
      throw ValueError(std::string("grasp: ") + ex.what());
    }
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "rule" && it.key() != "object" && it.key() != "gripper" && it.key() != "grasp")
        e.extra[it.key()] = it.value();
    return e;
  });
}

void WriteExemplarFile(const std::filesystem::path& file, const ExemplarFile& e) {
  nlohmann::json j = e.extra;
  j["rule"] = e.rule;
  j["object"] = e.object;
  j["gripper"] = e.gripper;
  j["grasp"] = GraspToJson(e.grasp);
  WriteJsonFile(file, j);
}

}  // namespace gf

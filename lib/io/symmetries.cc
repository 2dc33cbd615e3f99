#include "io/symmetries.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "core/error.h"
#include "core/transform.h"

namespace gf {

namespace {
Eigen::Vector3d Vector3FromJson(const nlohmann::json& j, const std::string& what) {
  if (!j.is_array() || j.size() != 3) throw ValueError(what + " is not a 3-vector");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) throw ValueError(what + " has a non-number entry");
    v[i] = j[i].get<double>();
  }
  if (!v.allFinite()) throw ValueError(what + " is not finite");
  return v;
}
}  // namespace

nlohmann::json SymmetriesToJson(const ObjectSymmetries& s) {
  nlohmann::json j = {{"discrete", nlohmann::json::array()}, {"continuous", nlohmann::json::array()}};
  for (const auto& T : s.discrete) j["discrete"].push_back(TransformToJson(T));
  for (const auto& c : s.continuous)
    j["continuous"].push_back({{"axis", {c.axis.x(), c.axis.y(), c.axis.z()}},
                               {"offset", {c.offset_m.x(), c.offset_m.y(), c.offset_m.z()}}});
  return j;
}

ObjectSymmetries SymmetriesFromJson(const nlohmann::json& j) {
  if (!j.is_object()) throw ValueError("symmetries is not an object");
  ObjectSymmetries s;
  if (j.contains("discrete")) {
    if (!j["discrete"].is_array()) throw ValueError("symmetries.discrete is not a list");
    for (size_t i = 0; i < j["discrete"].size(); ++i) {
      try {
        s.discrete.push_back(TransformFromJson(j["discrete"][i]));
      } catch (const ValueError& e) {
        throw ValueError("symmetries.discrete[" + std::to_string(i) + "]: " + e.what());
      }
    }
  }
  if (j.contains("continuous")) {
    if (!j["continuous"].is_array()) throw ValueError("symmetries.continuous is not a list");
    for (size_t i = 0; i < j["continuous"].size(); ++i) {
      const std::string what = "symmetries.continuous[" + std::to_string(i) + "]";
      const auto& jc = j["continuous"][i];
      if (!jc.is_object() || !jc.contains("axis")) throw ValueError(what + " has no axis");
      ContinuousSymmetry c;
      c.axis = Vector3FromJson(jc["axis"], what + ".axis");
      if (c.axis.norm() < 1e-9) throw ValueError(what + ".axis is zero");
      c.axis.normalize();
      if (jc.contains("offset")) c.offset_m = Vector3FromJson(jc["offset"], what + ".offset");
      s.continuous.push_back(c);
    }
  }
  return s;
}

std::vector<Eigen::Isometry3d> ExpandSymmetries(const ObjectSymmetries& s, double step_deg) {
  std::vector<Eigen::Isometry3d> discrete{Eigen::Isometry3d::Identity()};
  for (const auto& T : s.discrete)
    if (!T.isApprox(Eigen::Isometry3d::Identity(), 1e-12)) discrete.push_back(T);
  std::vector<Eigen::Isometry3d> turns{Eigen::Isometry3d::Identity()};
  const int steps = std::max(1, static_cast<int>(std::lround(360.0 / step_deg)));
  for (const auto& c : s.continuous)
    for (int k = 1; k < steps; ++k) {
      Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
      R.linear() = Eigen::AngleAxisd(2 * M_PI * k / steps, c.axis).toRotationMatrix();
      R.translation() = c.offset_m - R.linear() * c.offset_m;  // about the axis through the offset
      turns.push_back(R);
    }
  std::vector<Eigen::Isometry3d> all;
  for (const auto& C : turns)
    for (const auto& D : discrete) all.push_back(C * D);
  return all;
}

}  // namespace gf

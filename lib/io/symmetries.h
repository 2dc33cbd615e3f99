// An object's symmetries as a dataset states them (BOP's models_info.json, carried by capture.json
// and the labels' manifest as `symmetries`; docs/formats.md): rigid maps of the object onto itself in
// its own frame, which a pose error is measured up to.
#pragma once

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>
#include <vector>

namespace gf {

/// A rotation of any angle about `axis` through `offset_m` (object frame, metres) maps the object
/// onto itself.
struct ContinuousSymmetry {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
};

struct ObjectSymmetries {
  /// T_obj_obj' with p_obj = T * p_obj': each maps the object onto itself (the identity need not be listed).
  std::vector<Eigen::Isometry3d> discrete;
  std::vector<ContinuousSymmetry> continuous;
  bool empty() const { return discrete.empty() && continuous.empty(); }
};

/// {"discrete": [4x4 row-major, metres], "continuous": [{"axis": [3], "offset": [3] (m)}]}.
nlohmann::json SymmetriesToJson(const ObjectSymmetries& s);
/// @throws ValueError naming the entry for a wrong shape, a non-number, a non-rigid matrix or a zero axis.
ObjectSymmetries SymmetriesFromJson(const nlohmann::json& j);

/// Every symmetry as a transform, the identity first: the discrete ones (and the identity), each
/// combined with every turn of the continuous ones in steps of `step_deg` (bop_toolkit's
/// get_symmetry_transformations: R = R_cont R_disc, t = R_cont t_disc + t_cont).
std::vector<Eigen::Isometry3d> ExpandSymmetries(const ObjectSymmetries& s, double step_deg = 0.5);

}  // namespace gf

// labels/manifest.jsonl (docs/formats.md): one JSON sample a line. The one reader and writer of the
// format, shared by labels (writing, merging, checking), validate-labels, infer and evaluate.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"

namespace gf {

/// One labelled view (one manifest line). Only id, object, T_cam_obj and T_cam_grasp are required;
/// the other keys are optional (a hand-written manifest for validate-labels carries no images), and
/// the stage that needs one says so (LabelSample::Require...). Paths are as written, relative to the
/// manifest's folder `dir`.
struct LabelSample {
  std::filesystem::path dir;  ///< folder holding the manifest (not serialised)

  std::string id;      ///< unique within a manifest (a non-string id is read as its JSON text)
  std::string object;  ///< the object's name
  std::string camera;  ///< rig camera id; empty when absent
  std::string split;   ///< "train", "val" or "test"; empty when absent
  std::optional<double> turntable_deg;
  std::string gray, depth, mask;       ///< image paths; empty when absent (depth a 16-bit PNG)
  std::optional<double> depth_scale;   ///< metres per depth unit
  std::optional<PinholeCamera> intrinsics;  ///< the sample's own (after augmentation)
  Eigen::Isometry3d T_cam_obj = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_cam_grasp = Eigen::Isometry3d::Identity();
  std::vector<double> label12;                   ///< [tx, ty, tz, r00..r22]; empty when absent
  std::optional<Eigen::Isometry3d> T_obj_grasp;  ///< the exemplar pose the labels derive from
  std::optional<Eigen::Isometry3d> T_robot_cam;  ///< where the rig gives one
  /// The table in the sample's camera, written only where the turntable formula (below) does not give
  /// it: frames with their own poses (BOP scenes) or an object not at the table's origin.
  std::optional<Eigen::Isometry3d> T_cam_table;
  std::string gripper;       ///< gripper name; empty when absent
  std::string mesh;          ///< the object's mesh; empty when absent
  std::string srnet_target;  ///< SRNet target points (.npy); empty when absent
  /// Every other key (grasp_width_m, srnet_target_frame, source_frame, augmentation, ...), kept
  /// verbatim on rewrite.
  nlohmann::json extra = nlohmann::json::object();

  std::filesystem::path path_of(const std::string& relative) const { return dir / relative; }
  /// The turntable angle, 0 when absent.
  double turntable_or_zero() const { return turntable_deg.value_or(0.0); }
  /// The table in the sample's camera: `T_cam_table` when written, else the turntable formula
  /// T_cam_obj * Rz(-turntable) (T_table_obj the identity, as in our own captures).
  Eigen::Isometry3d T_cam_table_or_formula() const;
};

/// Reads every line of a manifest as JSON, for readers of keys this version does not type (tests,
/// tools). @throws InputError naming the file and line when the file is missing, a line is not JSON,
/// or a line is not a sample (an object with an "id").
std::vector<nlohmann::json> ReadManifest(const std::filesystem::path& file);

/// One manifest line as a sample. @throws ValueError for a missing required key, a value
/// of the wrong type, a pose that is not rigid or bad intrinsics.
LabelSample LabelSampleFromJson(const nlohmann::json& j, const std::filesystem::path& dir = {});
/// The manifest line of `s` (absent optional keys are not written; `extra` is merged in).
nlohmann::json LabelSampleToJson(const LabelSample& s);

/// Reads and types every sample of a manifest, its lines parsed on `threads` threads (0 = all cores; a
/// 100-object dataset's 108,000 lines took validate-labels 9 s on one). @throws InputError naming the
/// file and line for a missing file, a malformed line, a missing key or a pose that is not rigid (the
/// first such line, whatever the threads; lines that are not JSON before the others), or when it
/// holds no sample.
std::vector<LabelSample> ReadLabelManifest(const std::filesystem::path& file, int threads = 1);

/// Writes the samples, one line each (LabelSampleToJson), atomically; the same bytes for any `threads`.
void WriteManifest(const std::filesystem::path& file, const std::vector<LabelSample>& samples, int threads = 1);

/// The images of a sample, for the stages that need them. @throws ValueError naming the
/// missing key (gray, depth, mask, depth_scale or intrinsics).
void RequireImages(const LabelSample& s);

}  // namespace gf

// BOP (bop_toolkit layout, ../shared/EXTERNAL_FORMATS.md) in and out: one object of one scene into the
// capture layout with a pose per frame, and a labels folder out as one BOP scene (docs/formats.md).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/progress.h"

namespace gf {

struct BopImportOptions {
  std::string split = "test";  ///< the split folder under the dataset (test, val, train_pbr, ...)
  int scene = 0;               ///< scene id (folder {scene:06d}), >= 0
  int object = 1;              ///< obj_id of the object to import, >= 1
  /// Fit the support plane under the object from the depth outside its masks and record it as the
  /// capture's T_table_obj, so that `segment` finds the table (Capture::T_table_cam). Default true.
  bool fit_table = true;
  /// RANSAC inlier distance of that fit (m), > 0. Default 0.004.
  double table_inlier_m = 0.004;
  /// Points farther than this many model diameters from the object's centre are left out of the fit.
  /// Default 1.5, > 0.
  double table_radius_diameters = 1.5;

  /// Empty when valid, else the reason.
  std::string Check() const;
};

struct BopImportSummary {
  size_t frames = 0;          ///< images that show the object
  size_t images = 0;          ///< images of the scene
  size_t cameras = 0;         ///< distinct intrinsics
  size_t symmetries = 0;      ///< discrete + continuous symmetries of models_info.json
  size_t depth_clipped = 0;   ///< readings lost rescaling to one depth unit (images of different depth_scale)
  bool table_fitted = false;
  double table_inliers = 0;   ///< fraction of the fit's points on the plane
  double seconds = 0;
};

/// Imports object `options.object` of scene `options.scene` of `options.split` under `dataset_dir`
/// into the capture folder `out_dir` (capture.json with a T_cam_obj per frame, rgb/, depth/, mask/;
/// symmetries from models/models_info.json), built in a staging folder and moved into place when
/// complete. @throws InputError naming the file and key (missing files or keys, wrong types, NaN or
/// non-rigid poses, bad intrinsics, images or masks of another size than their depth image),
/// UsageError for bad options.
BopImportSummary ImportBop(const std::filesystem::path& dataset_dir, const std::filesystem::path& out_dir,
                           const BopImportOptions& options, int threads = 0, const ProgressFn& progress = {});

struct BopExportOptions {
  std::string split = "test";  ///< split folder written under --out
  int scene = 0;               ///< scene id written (folder {scene:06d})
  int object = 1;              ///< obj_id the labels' object gets

  std::string Check() const;
};

struct BopExportSummary {
  size_t images = 0;
  size_t cameras = 0;  ///< distinct intrinsics among the samples
  double seconds = 0;
};

/// Writes the labels folder `labels_dir` (manifest.jsonl and its images) as one BOP scene under
/// `out_dir`: <split>/<scene>/scene_camera.json, scene_gt.json, depth/, mask/, mask_visib/, rgb/ (the
/// gray crops as 3-channel PNGs), and models/models_info.json (+ obj_<id>.ply, the labels' mesh in mm)
/// with the labels' symmetries. Image ids are the manifest's order. Built in a staging folder.
/// @throws InputError naming the file (a sample without images, intrinsics or depth_scale).
BopExportSummary ExportBop(const std::filesystem::path& labels_dir, const std::filesystem::path& out_dir,
                           const BopExportOptions& options, const ProgressFn& progress = {});

}  // namespace gf

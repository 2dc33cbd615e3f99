// Camera-frame training labels (GPNet pairs and SRNet targets) with exact geometric augmentation.
//
// For every frame of a turntable capture: T_cam_obj from the rig and the turntable angle, the masked
// grayscale and depth images at the network's input size, and the label T_cam_grasp = T_cam_obj ·
// T_obj_grasp as a 4x4 and as GPNet's 12-vector [tx, ty, tz, r00..r22] (docs/formats.md).
//
// Every sample is the view of a virtual pinhole camera that shares the source camera's optical
// centre: its rotation R_sample_source (pan about +y, tilt about +x, roll about the optical axis)
// and its intrinsics (a square crop around the object and a scale change) are free, so the image is
// re-rendered exactly: a pure rotation about the optical centre moves no point relative to another
// along a ray (no parallax, no change of visibility), each sample pixel's ray meets exactly one
// source ray through the homography H = K_sample · R · K_source⁻¹, grayscale goes through that
// homography (cv::warpPerspective) and depth is re-projected point by point (back-project the source
// depth, rotate, take the new z). The label is pre-multiplied by the same rotation, so it stays
// exact. Photometric changes (gain, bias, noise) and depth noise leave the geometry alone.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/camera.h"
#include "core/options.h"
#include "core/progress.h"
#include "io/crop.h"  // SampleView, RenderSampleImages, the crop labels and infer share
#include "io/mesh_io.h"
#include "io/manifest.h"  // ReadManifest, used with these labels

namespace gf {

/// Random view changes of augmented samples; each is drawn uniformly in its range, per (seed,
/// object, frame, sample).
struct AugmentOptions {
  double pan_deg = 10.0;   ///< |rotation about the camera's +y axis| <= pan_deg
  double tilt_deg = 10.0;  ///< |rotation about +x| <= tilt_deg
  double roll_deg = 30.0;  ///< |rotation about the optical axis| <= roll_deg
  double scale_min = 0.75;  ///< object size relative to the unaugmented crop, drawn in [min, max]
  double scale_max = 1.10;
  double shift = 0.05;  ///< |offset of the object's centre from the image centre| <= shift * size (per axis)
  double gain_min = 0.8;  ///< grayscale gain drawn in [min, max]
  double gain_max = 1.2;
  double bias = 10.0;       ///< grayscale bias drawn in [-bias, bias] (grey levels)
  double gray_noise = 2.0;  ///< sigma of per-pixel grayscale noise (grey levels)
  double depth_noise_m = 0.0005;  ///< sigma of per-pixel depth noise (m)
  int max_redraws = 50;  ///< draws per sample before an out-of-view range is an error

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

/// Which masks labels uses: the frames' mask/ from segment (capture) or the render's capture/truth/.
enum class LabelMasks { kCapture, kTruth };
inline constexpr EnumNames<LabelMasks, 2> kLabelMasksNames{{{LabelMasks::kCapture, "capture"},
                                                             {LabelMasks::kTruth, "truth"}}};
/// The split of an object's samples: auto (a training object, views split train/val), train, or test
/// (the held-out object).
enum class LabelSplit { kAuto, kTrain, kTest };
inline constexpr EnumNames<LabelSplit, 3> kLabelSplitNames{
    {{LabelSplit::kAuto, "auto"}, {LabelSplit::kTrain, "train"}, {LabelSplit::kTest, "test"}}};

struct LabelsOptions {
  int size = CropOptions{}.size;  ///< network input width and height (px)
  double crop_margin = CropOptions{}.margin;  ///< unaugmented crop = object's extent * (1 + margin)
  LabelMasks mask = LabelMasks::kCapture;
  LabelSplit split = LabelSplit::kAuto;
  double val_fraction = 0.1;   ///< fraction of a training object's views in "val" with split auto
  int augment = 0;             ///< augmented samples per view, besides the unaugmented one
  AugmentOptions augmentation;
  double depth_scale = CropOptions{}.depth_scale;  ///< metres per unit of the written 16-bit depth
  /// depth steps larger than this are not interpolated across
  double depth_discontinuity_m = CropOptions{}.depth_discontinuity_m;
  int srnet_points = 2048;     ///< points sampled on the mesh for the SRNet target
  int contact_sheet_tiles = 48;  ///< samples shown on the contact sheet
  int contact_sheet_columns = 8;
  double exemplar_tolerance_m = 0.005;  ///< the exemplar's pad contacts must lie this close to the mesh
  std::string object;  ///< object name; empty = the exemplar's
  MeshLoadOptions mesh;  ///< how to read --mesh (units, up axis)

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

struct LabelsResult {
  std::string object;
  size_t views = 0;
  size_t samples = 0;
  size_t train = 0, val = 0, test = 0;
  size_t redraws = 0;  ///< augmentation draws rejected because the object left the view
  double seconds = 0;
  std::filesystem::path manifest;
};

/// Makes the labels of one object into `out_dir` (built in a staging folder and moved into place only
/// when complete). `mesh_file` is the object's mesh in the object frame (for the SRNet target and
/// copied beside the manifest); empty = `<capture>/../mesh.ply`.
/// @throws InputError for an exemplar of another object, a gripper the exemplar names that cannot be
/// found or loaded (naming its file), missing frames or images, empty masks, an augmentation range that
/// keeps the object out of view; UsageError for invalid options.
LabelsResult MakeLabels(const std::filesystem::path& capture_dir, const std::filesystem::path& exemplar_file,
                        const std::filesystem::path& mesh_file, const std::filesystem::path& out_dir,
                        const LabelsOptions& options, uint64_t seed, int threads,
                        const ProgressFn& progress = {}, const StagedFilesFn& add_files = {});

struct MergeResult {
  std::vector<std::string> objects;
  size_t samples = 0;
  size_t train = 0, val = 0, test = 0;
};

/// Joins label folders (or merged datasets) into one dataset: each input goes (hard-linked when
/// possible) under `<out>/objects/<name>/` and one manifest lists every sample with its paths
/// rewritten. @throws InputError for a missing or malformed input, or two inputs of the same name.
MergeResult MergeLabels(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& out_dir,
                        int threads = 0);


/// The figures of the acceptance checks, over every sample of a manifest.
struct LabelsCheck {
  size_t samples = 0;
  size_t augmented = 0;
  double max_label_error = 0;   ///< max |T_cam_grasp - T_cam_obj T_obj_grasp| and |label12 - T_cam_grasp|
  double median_surface_error_m = 0;  ///< over the depth pixels of augmented samples (all samples if none)
  double p95_surface_error_m = 0;
  size_t surface_points = 0;
  /// Tool point in each augmented sample vs the tool point of its source view (the unaugmented sample of
  /// the same object, camera and frame) mapped by the augmentation's homography; over
  /// `tool_point_samples` samples (augmented ones whose source sample is in the manifest).
  double max_tool_point_px = 0;
  size_t tool_point_samples = 0;
  /// The mesh projected through each sample's own intrinsics and T_cam_obj, against the sample's
  /// images: the smallest IoU with its mask, and the largest per-sample median |depth - mesh depth|
  /// over the pixels inside both.
  double min_mask_iou = 0;
  double max_median_depth_error_m = 0;
  size_t failed_samples = 0;     ///< samples whose own median surface error exceeds 1.5 mm
};

/// Checks a labels folder or merged dataset. `true_mesh` (object frame) overrides the manifest's mesh
/// (only for single-object folders); `pixel_stride` subsamples the depth pixels.
LabelsCheck CheckLabels(const std::filesystem::path& manifest_file, const std::filesystem::path& true_mesh = {},
                        int pixel_stride = 2, int threads = 0);

// ---- building blocks, exposed for tests and benchmarks ----

// SampleView and RenderSampleImages: io/crop.h, shared with infer --raw.

/// The crop framing of `options` (size, crop_margin, depth_scale, depth_discontinuity_m).
CropOptions CropOptionsOf(const LabelsOptions& options);

/// GPNet's 12-vector [tx, ty, tz, r00, r01, ..., r22].
std::vector<double> Label12(const Eigen::Isometry3d& T_cam_grasp);

}  // namespace gf
